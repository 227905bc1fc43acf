# A monostate curly1 filament (Table I), otherwise Table II.
defaults:
  - normal
filament:
  form: curly1

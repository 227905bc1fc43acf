# A monostate semicoiled filament (Table I), otherwise Table II.
defaults:
  - normal
filament:
  form: semicoiled

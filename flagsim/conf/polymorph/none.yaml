# No polymorphic transformations: every filament keeps its rest form.
start: null
times: null

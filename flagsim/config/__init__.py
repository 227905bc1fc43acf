"""Top layer: the typed configuration schema and the builder from config to model."""

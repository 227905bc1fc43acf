"""Top layer: tables from many results, figures, movies."""

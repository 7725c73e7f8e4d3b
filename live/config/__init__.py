"""Configuration: every section's defaults, bounds and comments stated once
(``sections``), the checker types (``checks``), the key -> checker table
(``schema``) and the loader that lays a user's file over the defaults."""

"""Configuration: every section's defaults, bounds and comments stated once
(``sections``, with the key -> checker table ``SCHEMA``), the checker types
(``schema``) and the loader that lays a user's file over the defaults."""

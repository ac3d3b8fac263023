"""Task files (TOML): one reader, the planar and the spatial schemas, the [sweep] table; degrees at the
edge, radians inside."""

//! Scene files (TOML, CGS units).

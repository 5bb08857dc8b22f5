"""Key paths live in :mod:`antagonist.keypaths` (one language for TOML data and parameter records)."""

from antagonist.keypaths import flatten_keys, format_path, parse_path, with_changes

__all__ = ["flatten_keys", "format_path", "parse_path", "with_changes"]

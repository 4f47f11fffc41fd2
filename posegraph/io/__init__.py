"""Files in and out: g2o pose graphs, trajectory formats, the bundled datasets, atomic writes, tables.

Submodules: ``g2o``, ``trajectory``, ``datasets``, ``atomic``, ``text``, ``tables``.
"""

from .g2o import encode_g2o, format_g2o, parse_g2o, read_g2o, write_g2o

__all__ = ["read_g2o", "parse_g2o", "write_g2o", "format_g2o", "encode_g2o"]

"""The shipped aircraft files: the VC10 tanker (vc10.toml) and the Tornado receiver (tornado.toml)."""

"""The recorder: a session to an MCAP file (channels, /state, raw input, metadata), and the
live app's Record switch."""

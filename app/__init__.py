"""The application around the controller: simulation, pointer sources, recording, CLI."""

"""Tests of the lab: its parts alone, its server over HTTP and WebSocket, its page in Chromium."""

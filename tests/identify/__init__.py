"""Tests of pendolo.identify (a package, for the shared independent simulator)."""

"""Figures: one small plotting module, one style, units on every axis."""

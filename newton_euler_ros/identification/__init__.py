"""Identification of the model's dynamic parameters from recorded data."""

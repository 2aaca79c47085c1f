"""Plotting and HTML viewers. Imported lazily; algorithm code never imports this package."""

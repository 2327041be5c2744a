"""`devstages sweep`: a curriculum over seeds and grid values, as independent runs, locally or
on Ray (see docs/ARCHITECTURE.md)."""

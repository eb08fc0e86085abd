"""The split-bottom ring shear cell scenario (docs/PHYSICS.md §3); its command line is
scenarios/split_bottom.py, whose docstring lists the modules."""

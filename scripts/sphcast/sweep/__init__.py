"""Sweeps: the batch runner (`sphcast batch`), its engines (local pool, Slurm through submitit), the metric registry clients fill, and the accuracy-cost report (`sphcast report`)."""

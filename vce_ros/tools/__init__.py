"""Command-line tools and reports.

Modules: cli and tune_cli (``vce_sim``), compare (run-file comparison), paper and
paper_fidelity (the paper report), transients (fidelity and robustness studies), plots
(shared plotting), demo.

May import: every lower folder (``engine``, ``plant``, ``runs``, ``control``) and modules of
``tools``.
"""

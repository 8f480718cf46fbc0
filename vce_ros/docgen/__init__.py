"""The README's and docs' generated blocks, from the code (``scripts/update_docs.py``).

Modules: render (block markers, the ``KINDS`` registry, rewriting and checking the files,
``main``), common (markdown pieces, the checkout root, cached runs the sections share), and one
module per group of generated sections: interface, model, studies, paper, json_fields.

May import: every other folder of ``vce_ros`` and modules of ``docgen``.
"""

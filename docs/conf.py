"""Sphinx configuration of the roadss documentation."""

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
sys.path.insert(0, os.path.abspath(".."))

project = "roadss"
author = "roadss developers"
copyright = "2026, roadss developers"
release = "0.1.0"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

numpydoc_show_class_members = False
numpydoc_validation_checks = set()
autodoc_member_order = "bysource"
autodoc_default_options = {
    # scikit-learn's inherited machinery is documented by scikit-learn
    "exclude-members": "set_fit_request, set_transform_request, set_output, set_params, "
    "get_params, "
    "get_metadata_routing, fit_transform, set_inverse_transform_request",
}
exclude_patterns = ["_build", "reproduction/*.md", "comparison/*.md", "studies/*.md"]
html_theme = "alabaster"
html_theme_options = {
    "description": "road profiles from a vehicle's own responses",
    "fixed_sidebar": True,
}
suppress_warnings = ["config.cache"]
# Cross-references are checked (sphinx-build -n). Other libraries' inventories cannot be fetched
# offline, so their names are left unresolved rather than reported.
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|matplotlib|control|pathlib|dataclasses|pandas|sklearn|scipy)\..*"),
    (r"py:.*", r"threadpoolctl\..*"),
    (r"py:.*", r"(pyproj|shapely|geopandas|pyogrio)\..*"),
]


def _figure_scraper(block, block_vars, gallery_conf):
    """Collect matplotlib figures an example made: pyplot's and any Figure objects it holds."""
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    seen = block_vars.setdefault("_roadss_seen", set())
    figures = [plt.figure(n) for n in plt.get_fignums()]
    figures += [v for v in block_vars["example_globals"].values() if isinstance(v, Figure)]
    paths = []
    for fig in figures:
        if id(fig) in seen:
            continue
        seen.add(id(fig))
        path = Path(next(block_vars["image_path_iterator"]))
        fig.savefig(path, dpi=100)
        paths.append(str(path))
    plt.close("all")
    return figure_rst(paths, gallery_conf["src_dir"])


sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": "/plot_",
    "image_scrapers": (_figure_scraper,),
    "download_all_examples": False,
    "remove_config_comments": True,
}

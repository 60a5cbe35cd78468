"""Build script: only the package list lives here; every other setting is in pyproject.toml.

pyproject.toml cannot both discover packages and install a folder under another name, and the
shipped YAML needs exactly that: the ``configs/`` folder of the checkout installs as the data
package ``hhamr_configs`` (found by :mod:`hhamr_arch.util.shipped`), so that no generic
top-level module ``configs`` lands in site-packages. Both lists are discovered, so a new
sub-package or preset folder is never left out of the wheel.
"""

from setuptools import find_namespace_packages, find_packages, setup

CODE = find_packages(include=["hhamr_arch*", "hhamr_env*", "policies*", "train*"])
# configs/ and its preset folders (scenarios, controllers/..., train, eval), as hhamr_configs.*
PRESETS = ["hhamr_configs", *(f"hhamr_configs.{p}" for p in find_namespace_packages("configs"))]

setup(
    packages=[*CODE, *PRESETS],
    package_dir={"hhamr_configs": "configs"},
    package_data={"*": ["py.typed"], **{p: ["*.yaml"] for p in PRESETS}},
)

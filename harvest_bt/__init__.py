"""harvest_bt: behaviour trees for fruit-harvesting robots (see README.md)."""

from harvest_bt import compiled as _compiled

_compiled.install()   # before any simulation module is imported: an edited one runs from its source

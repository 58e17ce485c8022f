"""The "SnapMC Contour" ParaView plugin: where it is, and loading it into ParaView 5.11.

In pvpython, pvbatch or ParaView's Python shell::

    import snapmc.paraview
    snapmc.paraview.load_plugin()          # then: SnapMCContour(Input=..., Isovalues=[...])

The plugin file itself is ``SnapMCContour.py`` (build tree: ``build/python/paraview/``; installed:
``<prefix>/share/snapmc/paraview/``); Tools > Manage Plugins > Load New... takes it too, once the
``inspect.getargspec`` shim below has run in that session (ParaView 5.11's Python plugin loader
imports it, and Python 3.11 removed it).
"""

import collections
import inspect
import os
from pathlib import Path

__all__ = ["plugin_path", "load_plugin", "install_getargspec_shim"]


def install_getargspec_shim():
    """Give ``inspect`` the ``getargspec`` ParaView 5.11's plugin loader imports (gone in
    Python 3.11): the first four fields of ``inspect.getfullargspec``. Harmless elsewhere."""
    if hasattr(inspect, "getargspec"):
        return
    spec = collections.namedtuple("ArgSpec", "args varargs keywords defaults")

    def getargspec(func):
        s = inspect.getfullargspec(func)
        return spec(s.args, s.varargs, s.varkw, s.defaults)

    inspect.getargspec = getargspec


def plugin_path():
    """The path of SnapMCContour.py beside this package (build tree or installation)."""
    here = Path(__file__).resolve().parent
    candidates = [here.parent / "paraview" / "SnapMCContour.py"]  # build/python/{snapmc,paraview}
    if len(here.parents) >= 4:  # <prefix>/lib/pythonX.Y/{site,dist}-packages/snapmc
        candidates.append(here.parents[3] / "share" / "snapmc" / "paraview" / "SnapMCContour.py")
    for c in candidates:
        if c.is_file():
            return str(c)
    raise FileNotFoundError("SnapMCContour.py not found; looked in " + ", ".join(str(c) for c in candidates))


def load_plugin(ns=None):
    """Apply the getargspec shim and ``paraview.simple.LoadPlugin`` the filter (into ``ns``, the
    caller's globals by default, so ``SnapMCContour(...)`` is defined there)."""
    install_getargspec_shim()
    from paraview import simple

    if ns is None:
        ns = inspect.currentframe().f_back.f_globals
    path = plugin_path()
    simple.LoadPlugin(path, remote=False, ns=ns)
    return path

"""liquepipe's Python tools, one package (Debian's python3, no PyPI):

- ``python3 -m liquepipe_tools.plot KIND DIR``: the plots of a results folder
  (KIND: consolidation, drag, flotation, dragging, study, calibration,
  yielded); liquepipe runs this itself after each command.
- ``liquepipe_tools.scene``: scene files edited key by key with tomlkit
  (comments kept), and scenes run with ``liquepipe``, for the benchmark and
  study scripts in scripts/ and for the tests.

The package lives in scripts/ of the source tree and in
<prefix>/share/liquepipe/scripts of an installation; put that folder on
PYTHONPATH (liquepipe does, for its plots).
"""

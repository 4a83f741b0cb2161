"""The ``selfright`` command line: a thin shell over the library (docs/cli.md).

:mod:`selfright.cli.app` holds the application, its one-line errors and the order of the
commands; :mod:`selfright.cli.options` the options that commands share and the checks of output
paths; :mod:`selfright.cli.output` the JSON and table output. One module per command group:

* :mod:`selfright.cli.presets`: ``presets``;
* :mod:`selfright.cli.reproduce`: ``reproduce``;
* :mod:`selfright.cli.sweep`: ``sweep``;
* :mod:`selfright.cli.design`: ``design``;
* :mod:`selfright.cli.plot`: ``plot``;
* :mod:`selfright.cli.analyze`: ``analyze``;
* :mod:`selfright.cli.reconstruct`: ``reconstruct``;
* :mod:`selfright.cli.simulate`: ``simulate`` and ``export-mjcf``;
* :mod:`selfright.cli.attempts`: ``attempts``;
* :mod:`selfright.cli.falling`: ``fall`` and ``opening-power``;
* :mod:`selfright.cli.landscape`: ``heading`` and ``landscape``;
* :mod:`selfright.cli.landscape_scan`: ``landscape-scan``;
* :mod:`selfright.cli.explore`: ``explore``;
* :mod:`selfright.cli.statics`: ``statics`` and ``statics-map``;
* :mod:`selfright.cli.calibrate`: ``calibrate``.
"""

from selfright.cli.app import app, main

__all__ = ["app", "main"]

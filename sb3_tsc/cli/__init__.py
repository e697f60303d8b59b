"""The command line of sb3-tsc (``python experiments/run.py``): options, commands and the entry point.

* :mod:`~sb3_tsc.cli.options`: argument types, option groups, and the run configurations the
  options describe;
* :mod:`~sb3_tsc.cli.commands`: ``main``, ``train``, ``evaluate``, ``compare`` and ``reproduce``;
* :mod:`~sb3_tsc.cli.parser`: the parser and :func:`main`, which turns every error into one line.

It parses arguments, builds one configuration and calls the runner; no algorithm lives here.
"""

from sb3_tsc.cli.parser import main, make_parser, one_line_error

__all__ = ["main", "make_parser", "one_line_error"]

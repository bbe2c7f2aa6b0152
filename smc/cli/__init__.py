"""The ``smc`` command line: a thin skin over the library.

Only this package prints or exits. Each command lives in its own module and
exposes one ``click`` command named ``command``; :mod:`smc.cli.main` gathers
them into the ``smc`` group.
"""

"""``python -m flagsim``: the ``flagsim`` command."""

from flagsim.cli.main import main

main()

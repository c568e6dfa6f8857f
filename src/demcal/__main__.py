"""``python -m demcal`` is the ``demcal`` command."""

from demcal.cli.main import main

main()

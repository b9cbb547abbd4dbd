"""``python -m dmgplan_cli``: the ``dmgplan`` command line."""

from dmgplan_cli.main import run

if __name__ == "__main__":
    run()

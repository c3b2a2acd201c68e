"""``python -m backstep``: see ``python -m backstep --help``."""

if __name__ == "__main__":  # (a spawned worker imports this module under another name)
    from .cli import main

    raise SystemExit(main())

from antagonist.cli.main import main

__all__ = ["main"]

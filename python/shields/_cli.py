"""The `shields` command of a pip-installed package: runs the binary installed with it."""
import os
import sys


def main():
    from . import executable
    exe = executable()
    os.execv(exe, [exe, *sys.argv[1:]])

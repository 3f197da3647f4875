#!/usr/bin/env python3
"""library_exports.py LIBRARY...: every library of src/ exports only the aniso:: API
(cmake/AnisoExports.map): each dynamic symbol it defines, demangled, names something in namespace
aniso (a function, data, or its type_info, vtable, thunk, guard variable), and it exports some.
Exit 77 (skip) without nm."""
import re
import shutil
import subprocess
import sys

ANISO = re.compile(r"^((typeinfo( name)?|vtable|VTT|guard variable) for "
                   r"|(non-virtual |virtual |covariant return )thunk to "
                   r"|reference temporary #\d+ for |construction vtable for .*-in-)?aniso::")


def main(libraries):
    if shutil.which("nm") is None:
        print("no nm: skipped")
        return 77
    failed = False
    for library in libraries:
        out = subprocess.run(["nm", "-D", "--defined-only", "-C", library], check=True,
                             capture_output=True, text=True).stdout
        names = [line.split(" ", 2)[2] for line in out.splitlines() if line.count(" ") >= 2]
        foreign = [n for n in names if not ANISO.match(n)]
        print(f"{library}: {len(names)} exported, {len(foreign)} outside namespace aniso")
        for name in foreign[:10]:
            print(f"  {name}")
        if foreign or not names:
            failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""Write fortran/option_table.f90's source from python/sphysics2d/options.py.

The core checks every option value it is handed against the same table the
Python side and the docs use (see options.py).  Run by meson at build time:
``python gen_option_table.py OPTIONS_PY OUTPUT_F90``.
"""

import importlib.util
import sys


def load_table(path):
    spec = importlib.util.spec_from_file_location("sph_options", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["sph_options"] = module      # dataclasses look the module up
    spec.loader.exec_module(module)
    return module


def real_literal(v):
    return f"{float(v)!r}_wp".replace("e+", "e")


def condition(opt, var):
    """A Fortran logical expression: true when `var` is allowed."""
    if opt.kind is int:
        if opt.choices:
            ok = " .or. ".join(f"{var} == {c}_ip" for c in opt.choices)
        else:
            parts = []
            if opt.lo != float("-inf"):
                parts.append(f"{var} >= {int(opt.lo)}_ip")
            if opt.hi != float("inf"):
                parts.append(f"{var} <= {int(opt.hi)}_ip")
            ok = " .and. ".join(parts) or ".true."
        special = [f"{var} == {int(s)}_ip" for s in opt.special]
    else:
        parts = [f"ieee_is_finite({var})"]
        if opt.lo != float("-inf"):
            parts.append(f"{var} {'>' if opt.lo_open else '>='} "
                         f"{real_literal(opt.lo)}")
        if opt.hi != float("inf"):
            parts.append(f"{var} {'<' if opt.hi_open else '<='} "
                         f"{real_literal(opt.hi)}")
        ok = " .and. ".join(parts)
        special = [f"{var} == {real_literal(s)}" for s in opt.special]
    return " .or. ".join([f"({ok})"] + special)


def wrap(line, indent):
    """A condition (no strings in it) as Fortran free-form lines of at most
    100 characters, cut before its .and. and .or."""
    out, rest = [], line
    while len(rest) > 90:
        cut = max(rest.rfind(" .and. ", 0, 90), rest.rfind(" .or. ", 0, 90))
        out.append(rest[:cut] + " &")
        rest = " " * (indent + 4) + rest[cut + 1:]
    out.append(rest)
    return "\n".join(out)


def function(name, kind_decl, options):
    lines = [
        f"    !> Why `value` may not be given to option `name` ('' when it",
        f"    !> may, and for a name the table does not hold).",
        f"    pure function {name}(name, value) result(why)",
        f"        character(len=*), intent(in) :: name",
        f"        {kind_decl}, intent(in) :: value",
        f"        character(len=:), allocatable :: why",
        f"        why = ''",
        f"        select case (name)",
    ]
    for opt in options:
        lines.append(f"        case ('{opt.name}')")
        lines.append(wrap(f"            if (.not. ({condition(opt, 'value')})) &", 12))
        lines.append(f"                why = 'must be {opt.allowed(with_names=False)}'")
    lines += ["        end select", f"    end function {name}", ""]
    return lines


def main(src, dst):
    table = load_table(src)
    options = list(table.OPTIONS.values())
    names = {o.name for o in options}
    options += [o for o in table.PHASE_OPTIONS.values() if o.name not in names]
    text = [
        "! Generated at build time by fortran/gen_option_table.py from",
        "! python/sphysics2d/options.py: edit the table there, not this file.",
        "!> The allowed value of every option, from the one option table.",
        "module option_table",
        "    use kinds, only: wp, ip",
        "    use, intrinsic :: ieee_arithmetic, only: ieee_is_finite",
        "    implicit none",
        "    private",
        "    public :: int_option_problem, real_option_problem",
        "contains",
        "",
    ]
    text += function("int_option_problem", "integer(ip)",
                     [o for o in options if o.kind is int])
    text += function("real_option_problem", "real(wp)",
                     [o for o in options if o.kind is float])
    text.append("end module option_table")
    with open(dst, "w") as fh:
        fh.write("\n".join(text) + "\n")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])

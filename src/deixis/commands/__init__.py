"""Subcommands of the ``deixis`` CLI, one module each (discovered by ``deixis.cli``), and the flags they share."""

from argparse import ArgumentParser, ArgumentTypeError, Namespace

from deixis.limits import MAX_SEED


def seed(text: str) -> int:
    """An argparse type: a whole-number seed in 0..MAX_SEED (``1e23`` is refused here, not by torch)."""
    try:
        value = int(text)
    except ValueError:
        raise ArgumentTypeError(f"must be a whole number from 0 to {MAX_SEED}, got {text[:40]!r}") from None
    if not 0 <= value <= MAX_SEED:
        raise ArgumentTypeError(f"must be a whole number from 0 to {MAX_SEED}, got {text[:40]!r}")
    return value

#: The help of every command's policy argument (``deixis.rl.policy.default_policy_name`` picks the default;
#: the name is spelled out here so that ``--help`` does not load torch).
POLICY_HELP = ("policy file or bundled name (default: anywhere-sphere, when bundled; else the bundled policy with "
               "the best held-out r_max)")


def add_bvh_options(parser: ArgumentParser) -> None:
    """The flags that steer how a BVH file is read and retargeted (other formats refuse them)."""
    group = parser.add_argument_group("BVH input")
    group.add_argument("--joint-map", default=None, metavar="MAP",
                       help="BVH joint names: cmu, mixamo, anatomical, deixis, auto (the rig matcher), or a YAML file "
                            "(default: detected)")
    group.add_argument("--unit", default=None, help="BVH length unit: m, cm, mm, inch, or metres per unit (default: detected)")
    group.add_argument("--up", default=None, help="BVH up axis: x, y, z, optionally signed (default: detected)")


def bvh_options(args: Namespace) -> dict:
    """The BVH flags that were given, as keyword arguments of ``deixis.motion.io.load``."""
    unit = args.unit
    if unit is not None:
        try:
            unit = float(unit)
        except ValueError:
            pass
    options = {"joint_map": args.joint_map, "unit": unit, "up": args.up}
    return {k: v for k, v in options.items() if v is not None}

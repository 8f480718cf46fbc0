"""The command line of every node, read as a ROS user expects, before rclpy starts (ROS-free).

``check_command_line`` gives an exit code for a command line that must not start the node:
``-h``/``--help`` prints the node's usage (the ROS arguments form and every parameter with
its default and allowed values) and exits 0 without creating a node; ``-p``, ``--param`` or
``--params-file`` outside ``--ros-args`` is an error that says to add ``--ros-args`` (rcl
would leave them to the program, which ignores them); a parameter name that the node does
not declare, given with ``-p`` or in a params file aimed at the node, is refused with the
nearest valid name (rcl would drop it silently). Such errors are one line on stderr, exit 2,
as is bad input in the options of ``vce_scenario``/``vce_replay`` (``input_error``).
``HelpFormatter`` is the help format of every executable (``vce_sim`` too).
"""

from __future__ import annotations

import argparse
import copy
import difflib
import re
import sys
import textwrap
from dataclasses import dataclass
from typing import Callable, NamedTuple

import yaml

from vce_ros.engine.inputs import MAX_MESSAGE, InputError, clip, read_yaml, shown
from vce_ros.plant.plant_wait import WAIT_S, check_wait_s


class ParamRow(NamedTuple):
    """One parameter of a node as ``--help`` and the docs show it (all text)."""

    name: str
    default: str
    allowed: str
    description: str


# declared by every rclpy node (Jazzy), so always valid names
ROS_PARAMETERS = (
    ParamRow("use_sim_time", "false", "true or false", "take ROS time from /clock"),
    ParamRow("start_type_description_service", "true", "true or false",
             "offer the type description service"))
PARAM_FLAGS = ("-p", "--param")
ROS_FLAGS = PARAM_FLAGS + ("--params-file", "-r", "--remap", "--log-level", "-e", "--enclave")


@dataclass(frozen=True)
class NodeCli:
    """A node's command line: program, node name and namespace, summary and parameters.

    ``rows()`` builds the parameter table (called for ``--help`` only: the plant's defaults
    come from the engine). With ``own_arguments`` the program parses its other arguments
    itself (argparse, which also prints ``--help``); only the ROS part is checked here.
    """

    prog: str
    node: str
    namespace: str
    summary: str
    names: tuple
    rows: Callable[[], list]
    example: str = ""
    own_arguments: bool = False


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """argparse help with every option's default (also of options without a help text).

    A help text that already says its default ("default: ...") is left as it is; a required
    option says so.
    """

    def _format_action(self, action):
        if not action.help and action.option_strings and action.default is not None:
            action = copy.copy(action)
            action.help = "default: %(default)s"
        return super()._format_action(action)

    def _get_help_string(self, action):
        if action.required and action.option_strings:
            return f"{action.help} (required)"
        if "default" in (action.help or "") or action.default is None:
            return action.help
        return super()._get_help_string(action)


def split_ros_args(argv):
    """(program arguments, ROS arguments) of ``argv[1:]``.

    ROS arguments run from each ``--ros-args`` to the next ``--`` or the end.
    """
    plain, ros, inside = [], [], False
    for arg in argv[1:]:
        if arg == "--ros-args":
            inside = True
        elif arg == "--" and inside:
            inside = False
        else:
            (ros if inside else plain).append(arg)
    return plain, ros


def _values_of(args, flags):
    return [args[i + 1] for i, a in enumerate(args[:-1]) if a in flags]


def node_fqn(ros_args, node, namespace):
    """Fully qualified node name after ``-r __ns:=`` and ``-r __node:=`` remaps."""
    for rule in _values_of(ros_args, ("-r", "--remap")):
        lhs, _, rhs = rule.partition(":=")
        if lhs == "__ns":
            namespace = rhs
        elif lhs in ("__node", "__name"):
            node = rhs
    return "/" + "/".join(p for p in (namespace.strip("/"), node) if p)


def _key_matches(key, fqn):
    """True when a params-file node key (``/**``, ``vce_plant``, ``/vce/*``) names ``fqn``."""
    if "/" not in key:
        return key == fqn.rsplit("/", 1)[-1] or key in ("*", "**")
    pattern = re.escape("/" + key.lstrip("/")).replace(r"\*\*", ".*").replace(r"\*", "[^/]*")
    return re.fullmatch(pattern, fqn) is not None


def _flatten(params, prefix=""):
    out = []
    for name, value in params.items():
        if isinstance(value, dict):
            out += _flatten(value, f"{prefix}{name}.")
        else:
            out.append(prefix + str(name))
    return out


def _file_parameters(path, fqn):
    """Parameter names that a params file sets for node ``fqn``.

    InputError if the file is not a YAML mapping that the safe loader reads (rcl would
    ignore tags and start the node with none of the file's parameters).
    """
    names = []
    for key, body in read_yaml(path, "params file").items():
        if isinstance(body, dict) and _key_matches(str(key), fqn):
            names += _flatten(body.get("ros__parameters") or {})
    return names


def rule_error(rule):
    """Why rcl would refuse the parameter rule ``rule`` (``[node:]name:=value``), or None.

    rcl reads the value as YAML and fails the whole start on a rule it cannot parse, with
    a log line of its own before the node's; this says it first, in one line.
    """
    name, sep, value = rule.partition(":=")
    if not sep or not name.rpartition(":")[2]:
        return f"-p {shown(rule)}: a parameter rule is NAME:=VALUE"
    try:
        parsed = yaml.safe_load(value)
    except yaml.YAMLError:
        return f"-p {shown(rule)}: the value is not YAML (a number, a string, true/false, [..])"
    if value.strip() == "" or parsed is None or isinstance(parsed, dict):
        return (f"-p {shown(rule)}: give a value (a number, a string, true/false or a "
                "list [..])")
    return None


def given_parameters(ros_args, fqn):
    """Names of the parameters that ROS arguments set for node ``fqn`` (``-p``, params files).

    A rule ``node:name:=value`` counts only when ``node`` is this node.
    """
    names = []
    for rule in _values_of(ros_args, PARAM_FLAGS):
        target, _, name = rule.partition(":=")[0].rpartition(":")
        if not target or target in (fqn, fqn.rsplit("/", 1)[-1]):
            names.append(name)
    for path in _values_of(ros_args, ("--params-file",)):
        names += _file_parameters(path, fqn)
    return names


def nearest_name(name, valid):
    """The valid name closest to ``name`` (difflib ratio)."""
    return difflib.get_close_matches(name, valid, n=1, cutoff=0.0)[0]


def ros_section(cli):
    """The ROS-arguments and parameters part of a node's usage text."""
    lines = ["ROS arguments (after --ros-args):",
             "  -p NAME:=VALUE        set a parameter (repeat for more)",
             "  --params-file FILE    parameters from a YAML file",
             f"  -r __ns:=/NAMESPACE   run in another namespace (default {cli.namespace})",
             "  --log-level LEVEL     debug, info, warn, error or fatal", "",
             "parameters (NAME = default; allowed values):"]
    for row in list(cli.rows()) + list(ROS_PARAMETERS):
        lines.append(f"  {row.name} = {row.default}; {row.allowed}")
        lines += textwrap.wrap(row.description, 92, initial_indent="      ",
                               subsequent_indent="      ")
    if cli.example:
        lines += ["", "example:", f"  {cli.example}"]
    return "\n".join(lines)


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line on stderr and exit code 2.

    argparse prints the whole usage before its error line; here the error names the argument
    and points to ``--help`` instead.
    """

    def error(self, message):
        """Print ``prog: error: message (see prog --help)`` and exit 2."""
        self.exit(2, f"{self.prog}: error: {clip(message, MAX_MESSAGE)} "
                     f"(see {self.prog} --help)\n")


def node_argument_parser(cli):
    """The argparse parser of a node program with arguments of its own (``own_arguments``).

    Its ``--help`` ends with the ROS arguments and the node's parameters (``ros_section``).
    """
    return OneLineParser(prog=cli.prog, description=textwrap.fill(cli.summary, 79),
                         epilog=ros_section(cli), formatter_class=HelpFormatter)


def own_command_line(cli, argv):
    """(exit code or None, parser, the non-ROS arguments) of a node with arguments of its own.

    The exit code is set when the command line must not start the node (see
    ``check_command_line``);
    otherwise the caller adds its arguments to ``parser`` and parses the returned list.
    """
    code = check_command_line(cli, argv)
    if code is not None:
        return code, None, None
    return None, node_argument_parser(cli), split_ros_args(argv)[0]


def usage(cli):
    """The full ``--help`` text of a node without arguments of its own."""
    return (f"usage: {cli.prog} [-h] [--ros-args [-p NAME:=VALUE ...] [--params-file FILE] "
            f"[-r __ns:=/NAMESPACE]]\n\n{textwrap.fill(cli.summary, 92)}\n\n{ros_section(cli)}")


def input_error(cli, error):
    """Print a bad-input error (text or InputError) as one line on stderr; returns 2."""
    print(f"{cli.prog}: error: {clip(error, MAX_MESSAGE)}", file=sys.stderr, flush=True)
    return 2


def check_command_line(cli, argv):
    """Exit code for a command line that must not start the node (help, errors), else None."""
    plain, ros = split_ros_args(argv)
    if not cli.own_arguments and ("-h" in plain or "--help" in plain):
        print(usage(cli))
        return 0
    for i, arg in enumerate(plain):
        if arg in ROS_FLAGS:
            rule = " ".join(plain[i:i + 2])
            fixed = " ".join([cli.prog, *plain[:i], *plain[i + 2:], "--ros-args", *ros, rule])
            return input_error(cli, f"'{rule}' is a ROS argument: put --ros-args before it "
                               f"({fixed})")
    if plain and not cli.own_arguments:
        return input_error(cli, f"unexpected argument {shown(plain[0])}; {cli.prog} takes "
                           "--help or --ros-args ... (see --help)")
    valid = list(cli.names) + [r.name for r in ROS_PARAMETERS]
    error = next(filter(None, map(rule_error, _values_of(ros, PARAM_FLAGS))), None)
    if error is not None:
        return input_error(cli, error)
    try:
        given = given_parameters(ros, node_fqn(ros, cli.node, cli.namespace))
    except InputError as exc:
        return input_error(cli, exc)
    for name in given:
        if name not in valid:
            return input_error(cli, unknown_parameter(name, valid, cli.prog))
    return None


def unknown_parameter(name, valid, prog):
    """The one line that refuses parameter ``name`` of node ``prog`` (``valid``: its names)."""
    return (f"unknown parameter {shown(name)}; did you mean {nearest_name(name, valid)!r}? "
            f"(all parameters: {prog} --help)")


NAMESPACE = re.compile(r"/|(/[A-Za-z_][A-Za-z0-9_]*)+")


def check_namespace(text: str) -> str:
    """A ``--namespace`` as ROS takes it (``/vce``, a leading slash added); else InputError."""
    ns = "/" + text.lstrip("/") if text else "/"
    if not NAMESPACE.fullmatch(ns):
        raise InputError(f"--namespace {shown(text)}: allowed a ROS namespace, tokens of "
                         "letters, digits and _ (not starting with a digit) separated by /, "
                         "e.g. /vce")
    return ns


def add_player_arguments(parser, namespace_help: str, wait_help: str) -> None:
    """Add the players' ``--namespace`` (of the plant) and ``--wait-s`` (for it)."""
    parser.add_argument("--namespace", default="/vce", help=namespace_help)
    parser.add_argument("--wait-s", type=float, default=WAIT_S, help=wait_help)


def check_player_arguments(opts) -> None:
    """``--wait-s`` and ``--namespace`` of a player checked (namespace normalised)."""
    check_wait_s(opts.wait_s)
    opts.namespace = check_namespace(opts.namespace)

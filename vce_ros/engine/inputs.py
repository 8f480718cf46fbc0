"""Bad input: the one exception type, a safe YAML reader and checks of a parsed document.

Every loader of an input file (engine YAML ``definition.load_engine``, map
``maps.tables.read_map``, scenario ``scenario.Scenario.load``, tuned volumes table
``tuning.adaptive.load_table``, run file ``vce_ros.runs.mcap_records.records``) raises
``InputError`` and nothing else on a bad file; so do the checks of numbers and names given
on a command line. Its message is one line of at most ``MAX_MESSAGE`` characters that names
the value and what is allowed; a quoted value is cut to ``MAX_SHOWN`` characters
(``shown``), so a huge rejected text never reaches a log line whole. The entry points
(``vce_sim``'s main, the nodes' mains) catch it once and exit with code 2.
"""
import math
import os
import re
import stat
from typing import NamedTuple

import yaml

MAX_SHOWN = 80      # characters of a quoted value in a message
MAX_MESSAGE = 400   # characters of a whole message
MAX_TEXT = 2**20  # characters of a text input file (a map has 20 k)
MAX_YAML_TEXT = 2**18  # characters of a YAML file (an engine YAML has 4 k; a scenario
# table of MAX_TABLE_POINTS points fits; PyYAML takes about 400 bytes a character)


class _SafeLoader(yaml.SafeLoader):
    """PyYAML's safe loader (plain data only) without aliases (``*name``: no alias bombs)."""

    def compose_node(self, parent, index):
        """A node of the document; an alias is a ComposerError."""
        if self.check_event(yaml.AliasEvent):
            raise _alias_refused(self.peek_event())
        return super().compose_node(parent, index)


_C_SAFE_LOADER = getattr(yaml, "CSafeLoader", None)  # libyaml's parser, where PyYAML has it


def _alias_refused(event):
    """The ComposerError of an alias event (aliases are refused: no alias bombs)."""
    return yaml.composer.ComposerError(None, None, "aliases (*name) are not allowed",
                                       event.start_mark)


def _load_plain_yaml(text):
    """The document of ``text`` by the safe constructor, refusing aliases.

    With libyaml (``_C_SAFE_LOADER``: 1.8 ms for the 6 kB engine YAML, against 10 ms in
    pure Python): its events are scanned for an alias first, then the text is loaded; the
    same resolver and constructor as ``_SafeLoader``, which is the fallback.
    """
    if _C_SAFE_LOADER is None:
        return yaml.load(text, Loader=_SafeLoader)
    for event in yaml.parse(text, Loader=_C_SAFE_LOADER):
        if isinstance(event, yaml.AliasEvent):
            raise _alias_refused(event)
    return yaml.load(text, Loader=_C_SAFE_LOADER)


def clip(text, limit=MAX_SHOWN):
    """``text`` on one line, cut to ``limit`` characters by an ellipsis in the middle.

    Both ends stay: the start of a value and the end of a path (its file name).
    """
    flat = " ".join(str(text).split())
    if len(flat) <= limit:
        return flat
    head = (limit - 3) // 2
    return flat[:head] + "..." + flat[len(flat) - (limit - 3 - head):]


def shown(value, limit=MAX_SHOWN):
    """``repr(value)`` cut to ``limit`` characters (for messages that quote a value)."""
    if isinstance(value, (str, bytes)) and len(value) > 4 * limit:
        value = value[:2 * limit] + value[-2 * limit:]  # repr of a huge text costs its size
    return clip(repr(value), limit)


def shown_path(path, limit=MAX_SHOWN):
    """A path quoted for a message: whole, or ``'...`` and its last characters (its name)."""
    text = str(path)
    return repr(text) if len(text) <= limit else "'..." + text[-limit + 4:] + "'"


class InputError(ValueError):
    """Bad input: a file or a value that is refused; the message is one bounded line."""

    def __init__(self, message):
        super().__init__(clip(message, MAX_MESSAGE))


def read_text(path, what, limit=MAX_TEXT):
    """The text of file ``path`` (UTF-8, at most ``limit`` characters); InputError if not.

    Only a regular file is opened: a FIFO or a device would block the open or the read.
    Messages name the file and what is wrong, never its content.
    """
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            raise InputError(f"{what} {shown(str(path))} is not a regular file")
        with open(path, encoding="utf-8") as fh:
            text = fh.read(limit + 1)
    except OSError as exc:
        raise InputError(f"{what} {shown(str(path))} cannot be read: "
                         f"{exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise InputError(f"{what} {shown(str(path))} is not a UTF-8 text file") from None
    if len(text) > limit:
        raise InputError(f"{what} {shown(str(path))} is longer than the {limit} characters "
                         "allowed")
    return text


def read_yaml(path, what):
    """The YAML mapping in file ``path`` by the safe loader (no Python tags); InputError if not.

    ``what`` names the kind of file in messages ("engine YAML", "scenario", ...).
    """
    text = read_text(path, what, MAX_YAML_TEXT)
    try:
        doc = _load_plain_yaml(text)
    except yaml.YAMLError as exc:
        raise InputError(f"{clip(path)}: not a valid {what}: {_yaml_problem(exc)}") from None
    except RecursionError:
        raise InputError(f"{clip(path)}: not a valid {what}: nested too deep") from None
    return mapping(doc, f"{clip(path)}: {what}")


def _yaml_problem(exc):
    """One line on what is wrong with a YAML text (a tag refused, a syntax error) and where."""
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}" if mark is not None else ""
    problem = getattr(exc, "problem", None) or type(exc).__name__
    tag = re.search(r"the tag '([^']*)'", problem)
    if isinstance(exc, yaml.constructor.ConstructorError) and tag:
        return f"the tag {shown(tag.group(1))}{where} is not allowed (plain YAML data only)"
    return f"YAML {clip(problem)}{where}"


def mapping(value, where):
    """``value`` if it is a mapping with text keys, else InputError naming ``where``."""
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise InputError(f"{where} is {kind_of(value)}; allowed: a mapping of names to values")
    return value


def kind_of(value):
    """A short description of a parsed YAML value for messages ("a list", "the number 3")."""
    if value is None:
        return "empty"
    if isinstance(value, (bool, int, float)):
        return f"the {type(value).__name__} {shown(value)}"
    if isinstance(value, str):  # not quoted: it may be a whole file that is not YAML
        return f"a text of {len(value)} characters"
    return f"a {type(value).__name__}"


def check_number(name, value, low, high, unit):
    """``value`` as a float if it is a finite number within [low, high], else InputError.

    Anything ``float()`` takes but a bool counts (numpy scalars; a text that reads as a
    number, such as a command-line argument).
    """
    allowed = f"allowed {low:g}..{high:g} {unit}".rstrip()
    try:
        v = None if isinstance(value, bool) else float(value)
    except (TypeError, ValueError, OverflowError):
        v = None
    if v is None:
        raise InputError(f"{name} {shown(value)} is not a number; {allowed}")
    if not math.isfinite(v) or not low <= v <= high:
        raise InputError(f"{name} {shown(value)} {unit} is outside the {allowed}".replace(
            "  ", " "))
    return v


def check_choice(name, value, choices):
    """``value`` if it is one of ``choices`` (texts), else InputError listing them."""
    if not isinstance(value, str) or value not in choices:
        raise InputError(f"{name} {shown(value)} unknown; allowed: {', '.join(choices)}")
    return value


class Num(NamedTuple):
    """Schema leaf: a number in [low, high] (unit for messages)."""

    low: float
    high: float
    unit: str = ""


class Range(NamedTuple):
    """Schema leaf: a pair [lowest, highest], both in [low, high], lowest < highest."""

    low: float
    high: float
    unit: str = ""


class Text(NamedTuple):
    """Schema leaf: a text of at most ``longest`` characters."""

    longest: int = 4096


def check_tree(doc, schema, where, key=""):
    """Check a parsed mapping against a nested schema (dict of Num/Range/Text/dict).

    Returns a copy with every schema key checked (numbers as floats); keys the schema does not
    name are kept as they are. InputError names ``where`` (the file), the dotted key and what
    is allowed.
    """
    out = dict(mapping(doc, f"{where}: {key}" if key else where))
    for name, rule in schema.items():
        dotted = f"{key}.{name}" if key else name
        if name not in out:
            raise InputError(f"{where}: {dotted} is missing; allowed: {describe(rule)}")
        out[name] = _check_leaf(out[name], rule, where, dotted)
    return out


def _check_leaf(value, rule, where, key):
    name = f"{where}: {key}"
    if isinstance(rule, dict):
        return check_tree(value, rule, where, key)
    if isinstance(rule, Num):
        return check_number(name, value, *rule)
    if isinstance(rule, Range):
        if not isinstance(value, list) or len(value) != 2:
            raise InputError(f"{name} is {kind_of(value)}; allowed: {describe(rule)}")
        pair = [check_number(f"{name}[{i}]", v, *rule) for i, v in enumerate(value)]
        if not pair[0] < pair[1]:
            raise InputError(f"{name} {shown(value)}: the first must be below the second")
        return pair
    if not isinstance(value, str) or not 0 < len(value) <= rule.longest:
        raise InputError(f"{name} is {kind_of(value)}; allowed: {describe(rule)}")
    return value


def describe(rule):
    """What a schema rule allows, in words."""
    if isinstance(rule, dict):
        return "a mapping with " + ", ".join(rule)
    if isinstance(rule, Num):
        return f"a number {rule.low:g}..{rule.high:g} {rule.unit}".rstrip()
    if isinstance(rule, Range):
        return f"[lowest, highest] within {rule.low:g}..{rule.high:g} {rule.unit}".rstrip()
    return f"a text of 1..{rule.longest} characters"

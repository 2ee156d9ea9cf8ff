#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Writes docs/configuration.md from the configuration structs in include/coconav.

Every struct whose name ends in Config, Weights or Options is listed with its fields: type,
default, and the field's doc comment (which carries the unit). Run from the repository root:
  python3 scripts/gen_config_docs.py            # rewrite docs/configuration.md
  python3 scripts/gen_config_docs.py --check    # exit 1 if the file is out of date
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
STRUCT = re.compile(r"^struct (\w+(?:Config|Weights|Options))\s*\{")
FIELD = re.compile(
    r"^  ((?:const )?[\w:<>, ]+?)\s+(\w+)\s*=\s*(.+?);\s*(?:///<\s*(.*))?$")
FIELD_BRACE = re.compile(r"^  ([\w:<>, ]+?)\s+(\w+)(\{.*\}|\s*=\s*\{.*\});\s*(?:///<\s*(.*))?$")
PLAIN = re.compile(r"^  ([\w:<>, ]+?)\s+(\w+);\s*(?:///<\s*(.*))?$")


def parse(path):
    out = []
    lines = path.read_text().splitlines()
    i = 0
    while i < len(lines):
        m = STRUCT.match(lines[i])
        if not m:
            i += 1
            continue
        name = m.group(1)
        doc = []
        j = i - 1
        while j >= 0 and lines[j].startswith("///"):
            doc.insert(0, lines[j][3:].strip())
            j -= 1
        fields = []
        pending = []
        i += 1
        depth = 1
        while i < len(lines) and depth > 0:
            line = lines[i]
            if depth == 1:
                s = line.strip()
                if s.startswith("///") and not s.startswith("///<"):
                    pending.append(s[3:].strip())
                else:
                    fm = FIELD.match(line) or FIELD_BRACE.match(line) or PLAIN.match(line)
                    if fm and "(" not in fm.group(1):
                        g = fm.groups()
                        ftype, fname = g[0].strip(), g[1]
                        default = g[2].strip() if len(g) == 4 else ""
                        if default.startswith("="):
                            default = default[1:].strip()
                        comment = (g[-1] or "").strip()
                        text = " ".join(pending + ([comment] if comment else []))
                        fields.append((fname, ftype, default, text))
                    pending = []
            depth += line.count("{") - line.count("}")
            i += 1
        if fields:
            out.append((name, path.relative_to(ROOT / "include"), " ".join(doc), fields))
    return out


CONSTANT = re.compile(r"inline constexpr [\w:]+ (k\w+) = (.+?);")


def constants():
    table = {}
    for h in (ROOT / "include" / "coconav").rglob("*.hpp"):
        for m in CONSTANT.finditer(h.read_text()):
            table[m.group(1)] = m.group(2).strip()
    return table


def resolve(default, table):
    m = re.fullmatch(r"(?:\w+::)*(k\w+)", default)
    if m and m.group(1) in table:
        return table[m.group(1)]
    return default


def render():
    table = constants()
    parts = [
        "# Configuration reference",
        "",
        "Generated from the headers by `scripts/gen_config_docs.py` (CI checks that it is up to "
        "date). Every struct validates itself (`validate()`, called by the constructors of the "
        "classes that take it) and throws `coconav::ConfigError` naming the field as "
        "`Struct::member`. Units are in the meaning column (SI: metres, seconds, radians).",
        "",
        "`PlannerConfig` (the reference composition) holds the stage configurations; sizes set "
        "there (`horizon`, `max_pedestrians`, `history_length`) are copied into the stages.",
        "",
    ]
    headers = sorted((ROOT / "include" / "coconav").rglob("*.hpp"))
    for h in headers:
        if "/eval/" in str(h):
            continue
        for name, rel, doc, fields in parse(h):
            parts.append(f"## `{name}` (`{rel}`)")
            parts.append("")
            if doc:
                parts.append(doc)
                parts.append("")
            parts.append("| field | type | default | meaning |")
            parts.append("|---|---|---|---|")
            for fname, ftype, default, text in fields:
                text = text.replace("|", "\\|")
                default = resolve(default, table).replace("|", "\\|")
                parts.append(f"| `{fname}` | `{ftype}` | `{default}` | {text} |")
            parts.append("")
    parts.append("Evaluation-only configurations (simulator, baselines) are documented in "
                 "[evaluation.md](evaluation.md) and [baselines.md](baselines.md).")
    parts.append("")
    return "\n".join(parts)


def main():
    target = ROOT / "docs" / "configuration.md"
    text = render()
    if "--check" in sys.argv:
        if not target.exists() or target.read_text() != text:
            print("docs/configuration.md is out of date: run scripts/gen_config_docs.py",
                  file=sys.stderr)
            return 1
        return 0
    target.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

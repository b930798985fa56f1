#!/usr/bin/env python3
"""Lists C++ functions longer than N lines (docs/conventions.md: "Function length").

    scripts/function_lengths.py [--max-lines 80] [--allow BuildKitchen,Concepts] [PATH ...]

PATH is a .cpp file or a folder searched for *.cpp (default: lib/). Prints `path:line name length`
for every function whose definition, from the line of its name to its closing brace, spans more
than --max-lines lines, and exits 1 when one of them is not in the --allow list (names, bare like
`ReadAscii` or qualified like `PlyReader::ReadAscii`), 2 on a bad command line or unreadable file.

A function is a top-level brace block whose head has a parameter list: blocks of `namespace`,
`extern "C"`, `class`, `struct` and `union` are scopes whose functions are measured one by one;
`enum` bodies and brace initialisers (`= {...}`, `T x{...}`) are data. Lambdas and local classes
count inside their function. Comments, string and character literals (raw strings included) and
preprocessor lines are blanked first, so braces in them do not count. Standard library only.
"""

import argparse
import os
import re
import sys

_SCOPE_KEYWORDS = re.compile(r"\b(namespace|class|struct|union|enum)\b")
_TEMPLATE_HEAD = re.compile(r"\btemplate\s*<")
_IDENTIFIER_END = re.compile(r"[A-Za-z_0-9>]\s*$")


def blank_non_code(text):
    """Returns text with comments, literals and preprocessor lines replaced by spaces (newlines
    kept, so line numbers stay), and extern "C" strings kept as `""` so the scope is seen."""
    out = []
    i, n = 0, len(text)
    line_start = True
    while i < n:
        c = text[i]
        if line_start and c == "#":
            # A preprocessor directive, with its backslash continuations.
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        if c == "\n":
            out.append(c)
            line_start = True
            i += 1
            continue
        if c in " \t\r\f\v":
            out.append(c)
            i += 1
            continue
        line_start = False
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
            continue
        if text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            out.append(_blank(text[i:end]))
            i = end
            continue
        raw = re.match(r'(?:u8|u|U|L)?R"([^()\\ \t\n]{0,16})\(', text[i:i + 24])
        if raw and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            close = ")" + raw.group(1) + '"'
            end = text.find(close, i + raw.end())
            end = n if end < 0 else end + len(close)
            out.append(_blank(text[i:end]))
            i = end
            continue
        if c == '"' or (c == "'" and not _is_digit_separator(text, i)):
            end = _literal_end(text, i)
            out.append('""' if c == '"' else "''")
            out.append(_blank(text[i + 2:end]) if end > i + 2 else "")
            i = end
            continue
        out.append(c)
        i += 1
    return "".join(out)


def _blank(s):
    return "".join("\n" if ch == "\n" else " " for ch in s)


def _is_digit_separator(text, i):
    # 1'000'000: a quote between two digits (hex digits included) is a separator, not a literal.
    return 0 < i < len(text) - 1 and text[i - 1].isalnum() and text[i + 1].isalnum()


def _literal_end(text, i):
    quote, j, n = text[i], i + 1, len(text)
    while j < n and text[j] != quote and text[j] != "\n":
        j += 2 if text[j] == "\\" else 1
    return min(j + 1, n)


class Function:
    def __init__(self, name, line, length):
        self.name, self.line, self.length = name, line, length


def find_functions(code):
    """Returns the functions of blanked C++ `code` (see blank_non_code)."""
    functions = []
    line_of = _line_index(code)
    # Each open scope: (kind, name). Kinds: "scope" (file, namespace, class) or "skip" (its
    # braces are counted but nothing inside is a function at this level).
    scopes = [("scope", "")]
    head_start = 0
    i, n = 0, len(code)
    while i < n:
        c = code[i]
        if c in ";}" and scopes[-1][0] == "scope":
            if c == "}" and len(scopes) > 1:
                scopes.pop()
            head_start = i + 1
        elif c == "{":
            head = code[head_start:i]
            kind = _classify(head)
            if kind == "init-in-head":
                # Part of the head: `b_{x}` in `: a_(x), b_{x} {`, `t_([] { ... }())`.
                i = _matching_brace(code, i) + 1
                continue
            close = _matching_brace(code, i)
            if kind in ("namespace", "class"):
                scopes.append(("scope", _class_name(head) if kind == "class" else ""))
                head_start = i + 1
            elif kind == "function":
                name, name_pos = _function_name(head)
                prefix = "::".join(s[1] for s in scopes if s[1])
                qualified = prefix + "::" + name if prefix else name
                first = line_of(head_start + name_pos)
                functions.append(Function(qualified, first, line_of(close) - first + 1))
                i, head_start = close + 1, close + 1
                continue
            else:  # data: skip the initialiser; the declaration ends at its `;`
                i = close + 1
                continue
        i += 1
    return functions


def _line_index(code):
    starts = [0] + [m.end() for m in re.finditer("\n", code)]

    def line_of(pos):
        lo, hi = 0, len(starts) - 1
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if starts[mid] <= pos:
                lo = mid
            else:
                hi = mid - 1
        return lo + 1

    return line_of


def _matching_brace(code, open_pos):
    depth = 0
    for j in range(open_pos, len(code)):
        if code[j] == "{":
            depth += 1
        elif code[j] == "}":
            depth -= 1
            if depth == 0:
                return j
    return len(code) - 1


def _blank_template_heads(head):
    """Blanks `template <...>` parameter lists, whose `class T` is no class body (offsets kept)."""
    while True:
        m = _TEMPLATE_HEAD.search(head)
        if not m:
            return head
        depth, j = 1, m.end()
        while j < len(head) and depth:
            depth += {"<": 1, ">": -1}.get(head[j], 0)
            j += 1
        head = head[:m.start()] + _blank(head[m.start():j]) + head[j:]


def _classify(head):
    code = _blank_template_heads(head).strip()
    if re.search(r'\bextern\s*""\s*$', code):
        return "namespace"
    paren = code.find("(")
    keyword = _SCOPE_KEYWORDS.search(code)
    if keyword and (paren < 0 or keyword.start() < paren):
        word = keyword.group(1)
        if word == "namespace":
            return "namespace"
        return "data" if word == "enum" else "class"
    if paren < 0 or code.endswith("="):
        return "data"
    if code.count("(") > code.count(")"):
        return "init-in-head"  # inside parentheses: a lambda or braces in an argument
    if _in_initializer_list(code) and _IDENTIFIER_END.search(code):
        return "init-in-head"
    return "function"


def _in_initializer_list(code):
    """True when `code` continues past a parameter list into `: member(x), ...`."""
    close = code.find(")")
    if close < 0:
        return False
    rest = re.sub("::", "  ", code[close:])
    return ":" in rest


def _function_name(head):
    """The (possibly qualified) name before the parameter list, and its offset in `head`."""
    code = _blank_template_heads(head)
    angle = 0
    for j, ch in enumerate(code):
        if ch == "<" and not code[:j].rstrip().endswith("operator"):
            angle += 1
        elif ch == ">" and angle and not code[:j].endswith("-"):
            angle -= 1
        elif ch == "(" and angle == 0:
            m = re.search(r"((?:[A-Za-z_]\w*\s*::\s*)*~?(?:operator\s*[^\s\w(]+|[A-Za-z_]\w*))\s*$",
                          code[:j])
            if m:
                name = re.sub(r"\s+", "", m.group(1))
                return name, m.start(1)
            break
    stripped = head.lstrip()
    return "?", len(head) - len(stripped)


def _class_name(head):
    m = re.search(r"\b(?:class|struct|union)\s+(?:\[\[[^\]]*\]\]\s*)?([A-Za-z_]\w*)", head)
    return m.group(1) if m else ""


def cpp_files(paths):
    for path in paths:
        if os.path.isdir(path):
            for root, dirs, files in os.walk(path):
                dirs.sort()
                for name in sorted(files):
                    if name.endswith(".cpp"):
                        yield os.path.join(root, name)
        else:
            yield path


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paths", nargs="*", default=["lib"], help=".cpp files or folders")
    parser.add_argument("--max-lines", type=int, default=80, help="longest allowed (default 80)")
    parser.add_argument("--allow", default="", help="comma-separated names allowed to be longer")
    args = parser.parse_args(argv)
    if args.max_lines < 1:
        parser.error(f"--max-lines must be at least 1 (got '{args.max_lines}')")
    allowed = {name.strip() for name in args.allow.split(",") if name.strip()}
    failed = False
    for path in cpp_files(args.paths):
        try:
            with open(path, encoding="utf-8", errors="replace") as f:
                text = f.read()
        except OSError as e:
            print(f"function_lengths.py: cannot read {path}: {e.strerror}", file=sys.stderr)
            return 2
        for fn in find_functions(blank_non_code(text)):
            if fn.length <= args.max_lines:
                continue
            ok = fn.name in allowed or fn.name.split("::")[-1] in allowed
            failed = failed or not ok
            print(f"{path}:{fn.line} {fn.name} {fn.length}" + (" (allowed)" if ok else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

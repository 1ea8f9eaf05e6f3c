#!/usr/bin/env python3
"""CTest layering.function_length (issue 37, item 3): no function in src/ or
meshing/ is longer than --max-lines lines (150), so the long functions issue
20 split do not come back.

A function is a brace block at namespace or class scope that is not itself a
namespace, class, struct, union or enum, nor a brace initializer of a
variable; its length runs from the first line of its declaration to its
closing brace, so lambdas and blocks inside it count towards it. Comments,
string and character literals are blanked before the braces are matched.

The checker first checks itself on generated sources (a function of
max-lines + 1 lines must be reported, one of max-lines lines must not, nor a
long table or class), so the test cannot pass by finding nothing."""
import argparse
import os
import re
import sys

SCOPE = re.compile(r"^\s*(template\s*<.*>\s*)?(inline\s+)?(namespace|class|struct|union|enum)\b"
                   r"|^\s*extern\s+\"", re.S)
INIT_LIST = re.compile(r"\)\s*(noexcept\s*)?:(?!:)")
CONTROL = re.compile(r"^\s*(if|for|while|switch|catch|do|else|try)\b")
NAME = re.compile(r"([~\w:<>,\s\*&]*?)\s*\(", re.S)


def blank(text):
    """The source with comments and literals replaced by spaces (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            end = text.find(")" + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum():  # a digit separator: 1'000
                out.append(c)
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (min(j, n) - i - 1) + (c if j < n else ""))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(text):
    """(name, first line, last line) of each function-like block at namespace or class scope."""
    src = blank(text)
    line = 1
    stack = []  # kinds of the open blocks: "scope", "function", "other"
    header = []
    found = []
    start_line = [None]  # the line of the header's first visible character
    for i, c in enumerate(src):
        if c == "\n":
            line += 1
        if c == "{":
            head = "".join(header)
            if any(k in ("function", "other") for k in stack):
                stack.append("other")
            elif SCOPE.match(head):
                stack.append("scope")
            elif INIT_LIST.search(head) and re.search(r"\w\s*$", head):
                # a member's brace initializer in a constructor's list: the
                # declaration goes on to the body
                stack.append("init")
                header.append(c)
                continue
            elif "(" not in head or re.search(r"=\s*$", head) or CONTROL.match(head):
                # a variable's brace initializer (a table), or no declaration
                stack.append("other")
            else:
                stack.append("function")
                m = NAME.search(head)
                name = re.sub(r"\s+", " ", m.group(1)).strip() if m else "?"
                name = name.split(" ")[-1] if name else "?"
                found.append([name, start_line[0] or line, None])
            header = []
            start_line[0] = None
        elif c == "}":
            kind = stack.pop() if stack else "scope"
            if kind == "init":
                header.append(c)
                continue
            if kind == "function":
                found[-1][2] = line
                found[-1] = tuple(found[-1])
            header = []
            start_line[0] = None
        elif c == ";":
            if not any(k in ("function", "other") for k in stack):
                header = []
                start_line[0] = None
            # a ';' inside a function does not matter
        else:
            if not any(k in ("function", "other") for k in stack):
                if start_line[0] is None and not c.isspace():
                    start_line[0] = line
                header.append(c)
                # an access specifier or a preprocessor line ends a header
                if c == "\n":
                    head = "".join(header)
                    last = head.rstrip("\n").split("\n")[-1]
                    if last.strip().startswith("#") or re.match(r"^\s*(public|private|protected)\s*:\s*$", last):
                        header = []
                        start_line[0] = None
    return [f for f in found if isinstance(f, tuple)]


def too_long(paths, max_lines):
    bad = []
    for p in paths:
        for name, first, last in functions(open(p, encoding="utf-8").read()):
            n = last - first + 1
            if n > max_lines:
                bad.append((p, name, first, n))
    return bad


def self_test(max_lines, tmp):
    """The checker finds a function of max_lines + 1 lines and none of max_lines."""
    body = lambda n: "\n".join(f"  x += {k}; // {{ not a brace" for k in range(n - 2))
    cases = {
        "long": (f"namespace a {{\nint f(int x)\n{{\n{body(max_lines)}\n  return x;\n}}\n}}\n", 1),
        "exact": (f"namespace a {{\nint f(int x)\n{{\n{body(max_lines - 2)}\n  return x;\n}}\n}}\n", 0),
        "member": (f"class C\n{{\npublic:\n  int g(int x) const\n  {{\n{body(max_lines)}\n  return x;\n  }}\n}};\n", 1),
        "ctor": (f"C::C(int x) : _x(x), _y{{x}}\n{{\n{body(max_lines)}\n}}\n", 1),
        "table": ("const int t[] = {\n" + "\n".join(f"  {k}," for k in range(2 * max_lines)) + "\n};\n", 0),
        "class": ("struct S\n{\n" + "\n".join(f"  int m{k};" for k in range(2 * max_lines)) + "\n};\n", 0),
        "strings": (f"void h()\n{{\n  const char* s = \"}}}}\";\n{body(max_lines - 2)}\n}}\n", 0),
    }
    failed = 0
    for label, (text, expected) in cases.items():
        path = os.path.join(tmp, f"self_{label}.cpp")
        open(path, "w").write(text)
        got = len(too_long([path], max_lines))
        if got != expected:
            print(f"FAIL self-test '{label}': {got} long function(s) found, {expected} expected")
            failed += 1
    return failed


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--source", required=True, help="the repository's top directory")
    ap.add_argument("--max-lines", type=int, default=150)
    ap.add_argument("--work", required=True, help="a folder for the self-test's sources")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    failed = self_test(a.max_lines, a.work)
    paths = []
    for top in ("src", "meshing"):
        for root, _, files in os.walk(os.path.join(a.source, top)):
            paths += [os.path.join(root, f) for f in sorted(files) if f.endswith((".cpp", ".h", ".hpp"))]
    count = sum(len(functions(open(p, encoding="utf-8").read())) for p in paths)
    bad = too_long(paths, a.max_lines)
    for p, name, first, n in bad:
        print(f"FAIL {os.path.relpath(p, a.source)}:{first}: {name} is {n} lines (at most {a.max_lines})")
    print(f"{count} functions in {len(paths)} files of src/ and meshing/; {len(bad)} over {a.max_lines} lines")
    if count < 100:
        print(f"FAIL only {count} functions found: the checker no longer reads this code")
        failed += 1
    sys.exit(1 if failed or bad else 0)


if __name__ == "__main__":
    main()

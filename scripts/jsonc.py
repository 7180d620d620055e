"""JSON with comments, as jumpsim reads it: // to the end of the line and /* ... */ are
comments outside strings. Standard library only; used by the plotting scripts and the tests."""

import json


def strip_comments(text):
    """The text with its comments replaced by spaces (line breaks kept, so that a JSON error
    still names the right line)."""
    out, i, n = [], 0, len(text)
    in_string = False
    while i < n:
        c = text[i]
        if in_string:
            out.append(c)
            if c == "\\" and i + 1 < n:
                out.append(text[i + 1])
                i += 1
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
            out.append(c)
        elif text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
            continue
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            if j < 0:
                raise ValueError("a /* comment is never closed")
            out.append("".join(ch if ch == "\n" else " " for ch in text[i:j + 2]))
            i = j + 2
            continue
        else:
            out.append(c)
        i += 1
    return "".join(out)


def loads(text):
    return json.loads(strip_comments(text))


def load(path):
    with open(path, encoding="utf-8") as f:
        return loads(f.read())

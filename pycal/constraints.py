"""A study's constraints: linear inequalities of the microparameters (`tau_c - sigma_c >= 100`),
read by a small tokenizer (no eval)."""

from __future__ import annotations

import re

from .declarations import PARAMETERS, Constraint, StudyError

_TOKEN = re.compile(r"\s*(?:(\d+(?:\.\d*)?(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)|"
                    r"([A-Za-z_][A-Za-z0-9_]*)|(>=|<=|[-+*]))")


def parse_constraint(text: str, file="study", key="constraints") -> Constraint:
    """Parse a linear inequality such as `tau_c - sigma_c >= 100` (no eval: a small tokenizer).

    Terms are `[number *] name` or numbers, joined by + and -, on either side of >= or <=."""
    if not isinstance(text, str):
        raise StudyError(file, key, f"must be text such as 'tau_c - sigma_c >= 100', got {text!r}")
    pos, tokens = 0, []
    while pos < len(text.rstrip()):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise StudyError(file, key, f"cannot read {text!r} at {text[pos:].strip()!r}")
        tokens.append(m.group(1) or m.group(2) or m.group(3))
        pos = m.end()
    ops = [t for t in tokens if t in (">=", "<=")]
    if len(ops) != 1:
        raise StudyError(file, key, f"{text!r} needs exactly one >= or <=")
    split = tokens.index(ops[0])
    coeffs: dict[str, float] = {}
    const = 0.0
    for side, part in ((1.0, tokens[:split]), (-1.0, tokens[split + 1:])):
        if not part:
            raise StudyError(file, key, f"{text!r} has an empty side")
        sign, i = 1.0, 0
        expect_term = True
        while i < len(part):
            t = part[i]
            if t in "+-" and expect_term:
                sign *= -1.0 if t == "-" else 1.0
                i += 1
                continue
            if not expect_term:
                if t not in "+-":
                    raise StudyError(file, key, f"{text!r} is not linear (at {t!r})")
                expect_term, sign = True, (-1.0 if t == "-" else 1.0)
                i += 1
                continue
            number, name = 1.0, None
            if _is_number(t):
                number = float(t)
                i += 1
                if i < len(part) and part[i] == "*":
                    i += 1
                    if i >= len(part) or _is_number(part[i]) or part[i] in "+-*":
                        raise StudyError(file, key, f"{text!r} is not linear")
                    name = part[i]
                    i += 1
            elif t == "*":
                raise StudyError(file, key, f"{text!r} is not linear (at '*')")
            else:
                name = t
                i += 1
                if i < len(part) and part[i] == "*":
                    raise StudyError(file, key, f"{text!r} is not linear (write number * name)")
            if name is not None and name not in PARAMETERS:
                raise StudyError(file, key, f"{text!r} names unknown parameter {name!r}; "
                                            f"known: {', '.join(PARAMETERS)}")
            if name is None:
                const += side * sign * number
            else:
                coeffs[name] = coeffs.get(name, 0.0) + side * sign * number
            expect_term = False
        if expect_term:
            raise StudyError(file, key, f"{text!r} ends in an operator")
    coeffs = {k: v for k, v in coeffs.items() if v != 0.0}
    if not coeffs:
        raise StudyError(file, key, f"{text!r} names no parameter")
    flip = 1.0 if ops[0] == ">=" else -1.0
    return Constraint(text=text, coefficients=tuple((k, flip * v) for k, v in coeffs.items()),
                      rhs=-flip * const)


def _is_number(token: str) -> bool:
    return token[0].isdigit() or token[0] == "."

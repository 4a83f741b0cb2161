r"""MkDocs hook: the site's math as MathML, written when the site is built.

``pymdownx.arithmatex`` (generic mode) marks each formula of a page, and of a docstring that the
API reference shows, as ``<span class="arithmatex">\(...\)</span>`` (inline) or
``<div class="arithmatex">\[...\]</div>`` (display). This hook replaces each by the MathML that
``latex2mathml`` writes for it, which browsers show natively: no page loads a script or a font
to show its math, and the site reads the same offline.

Where ``latex2mathml`` writes what browsers show badly, the MathML is mended: a function's name
(``\cos t``, ``\operatorname{atan2}``) is one upright word with a thin space on each side, as TeX
sets it (none before an opening parenthesis); a prime is the prime character, not a
superscript of one; ``\mathbb{1}`` and the other styled letters are Unicode's mathematical
alphanumerics (browsers ignore ``mathvariant``); a delimiter after a size command
(``\big\lfloor``) is its character; ``\pm``, ``\perp``, ``\sim`` and ``\setminus`` are
operators, spaced as such; and ``\mathrel{+}=`` is the one operator ``+=``.

A formula with a command that ``latex2mathml`` does not know (it would show the command's name)
fails the build, and so does one that it cannot parse.
"""

from __future__ import annotations

import html
import re
from typing import Any

from latex2mathml.converter import convert

_FORMULA = re.compile(r'<(?P<tag>span|div) class="arithmatex">(?P<tex>.*?)</(?P=tag)>', re.S)
_DELIMITERS = {"span": ("\\(", "\\)"), "div": ("\\[", "\\]")}
_UNKNOWN = re.compile(r">(\\[A-Za-z]+)<")
_OPERATORNAME = re.compile(r"\\operatorname\{([A-Za-z0-9]+)\}")
_FUNCTIONS = (
    "arccos|arcsin|arctan|arg|cos|cosh|cot|coth|csc|deg|dim|exp|lg|ln|log|sec|sin|sinh|tan|tanh"
)
_THIN = '<mspace width="0.167em" />'
# An ordinary symbol's end, after which TeX puts a thin space before a function's name.
_AFTER_ORDINARY = re.compile(r"(?:</mi>|</mn>|</msub>|</msup>|</mfrac>|</mstyle>)$")
# What TeX puts no thin space before, after a function's name: an opening parenthesis or
# bracket, or the end of a group.
_NO_SPACE_BEFORE = re.compile(r"^(?:<mo[^>]*>(?:&#x00028;|\(|&#x0005B;|\[)</mo>|</m)")
# Operators that latex2mathml writes as identifiers (±, ⟂, ∼, ⧵), which browsers do not space.
_OPERATOR_MI = re.compile(r"<mi>(&#x000B1;|&#x027C2;|&#x0007E;|&#x029F5;)</mi>")
_PRIME = re.compile(r"<msup>(<mi>[^<]*</mi>)<mi>&#x02032;</mi></msup>")
_RELATION = re.compile(r"<mo><mrow><mo>([^<]*)</mo></mrow></mo>(<mo>&#x0003D;</mo>)?")
# Delimiters that latex2mathml leaves as TeX after a size command (\big\lfloor x \big\rfloor).
_SIZED = re.compile(r"(<mo [^>]*>)\\(?P<name>[A-Za-z]+)</mo>")
_DELIMITER = {
    "lfloor": "&#x0230A;",
    "rfloor": "&#x0230B;",
    "lceil": "&#x02308;",
    "rceil": "&#x02309;",
    "langle": "&#x027E8;",
    "rangle": "&#x027E9;",
    "lvert": "|",
    "rvert": "|",
    "vert": "|",
    "lVert": "&#x02016;",
    "rVert": "&#x02016;",
    "Vert": "&#x02016;",
}
_VARIANT = re.compile(
    r'<(?P<tag>m[ino])(?P<pre>[^>]*?) mathvariant="(?P<v>[a-z-]+)"(?P<post>[^>]*)>'
    r"(?P<text>[^<]*)</(?P=tag)>"
)
# The variants that MathML Core leaves to the font (browsers show mathvariant="normal" only),
# as the first capital, small letter and digit of Unicode's mathematical alphanumerics.
_ALPHANUMERIC = {
    "bold": (0x1D400, 0x1D41A, 0x1D7CE),
    "double-struck": (0x1D538, 0x1D552, 0x1D7D8),
    "script": (0x1D49C, 0x1D4B6, None),
    "fraktur": (0x1D504, 0x1D51E, None),
    "sans-serif": (0x1D5A0, 0x1D5BA, 0x1D7E2),
}
# Letters that Unicode has outside the block of mathematical alphanumerics.
_HOLES = {
    "double-struck": dict(zip("CHNPQRZ", "ℂℍℕℙℚℝℤ", strict=True)),
    "script": dict(zip("BEFHILMRego", "ℬℰℱℋℐℒℳℛℯℊℴ", strict=True)),
    "fraktur": dict(zip("CHIRZ", "ℭℌℑℜℨ", strict=True)),
}


def _styled(text: str, variant: str) -> str | None:
    """``text`` in Unicode's letters of ``variant``, or None where it has none for a character."""
    upper, lower, digit = _ALPHANUMERIC[variant]
    out = []
    for char in text:
        if char in _HOLES.get(variant, {}):
            out.append(_HOLES[variant][char])
        elif "A" <= char <= "Z":
            out.append(chr(upper + ord(char) - ord("A")))
        elif "a" <= char <= "z":
            out.append(chr(lower + ord(char) - ord("a")))
        elif "0" <= char <= "9" and digit is not None:
            out.append(chr(digit + ord(char) - ord("0")))
        else:
            return None
    return "".join(out)


def _restyle(match: re.Match[str]) -> str:
    variant, text = match.group("v"), html.unescape(match.group("text"))
    styled = _styled(text, variant) if variant in _ALPHANUMERIC else None
    if styled is None:
        return match.group(0)
    tag = match.group("tag")
    upright = ' mathvariant="normal"' if tag == "mi" and len(styled) == 1 else ""
    return f"<{tag}{match.group('pre')}{upright}{match.group('post')}>{styled}</{tag}>"


def _sized(match: re.Match[str]) -> str:
    name = match.group("name")
    return match.group(1) + _DELIMITER[name] + "</mo>" if name in _DELIMITER else match.group(0)


def _relation(match: re.Match[str]) -> str:
    return f"<mo>{match.group(1)}{'=' if match.group(2) else ''}</mo>"


def _spaced(mathml: str, operators: set[str]) -> str:
    """Thin spaces around the functions' names (module docstring); ``operators`` are the names
    of ``\\operatorname``, which are written as text."""
    names = [rf"<mi>(?:{_FUNCTIONS})</mi>"] + [rf"<mtext>{re.escape(n)}</mtext>" for n in operators]
    name = "|".join(names)
    function = re.compile(
        rf"(?<!<msup>)(?<!<msub>)(?:{name}|<msup>(?:{name})<mn>[0-9]+</mn></msup>)"
    )
    out, end = [], 0
    for match in function.finditer(mathml):
        before, after = mathml[end : match.start()], mathml[match.end() :]
        space_before = _AFTER_ORDINARY.search(mathml[: match.start()]) is not None
        out += [before, _THIN if space_before else "", match.group(0)]
        out.append("" if _NO_SPACE_BEFORE.match(after) else _THIN)
        end = match.end()
    return "".join(out) + mathml[end:]


def to_mathml(tex: str, *, display: bool) -> str:
    """The MathML of a TeX formula (without delimiters); ValueError if it is not shown whole."""
    operators = set(_OPERATORNAME.findall(tex))
    tex = _OPERATORNAME.sub(r"\\text{\1}", tex.strip())
    try:
        mathml = convert(tex, display="block" if display else "inline")
    except Exception as error:  # latex2mathml raises its own exceptions and others
        raise ValueError(f"cannot convert the formula {tex!r}: {error}") from error
    mathml = _RELATION.sub(_relation, _SIZED.sub(_sized, mathml))
    unknown = _UNKNOWN.findall(mathml)
    if unknown:
        raise ValueError(f"unknown TeX command {', '.join(unknown)} in the formula {tex!r}")
    mathml = _PRIME.sub(r"\1<mo>&#x02032;</mo>", _OPERATOR_MI.sub(r"<mo>\1</mo>", mathml))
    return _spaced(_VARIANT.sub(_restyle, mathml), operators)


def math_to_mathml(page_html: str) -> str:
    """A page's HTML with each arithmatex formula replaced by its MathML (module docstring)."""

    def replace(match: re.Match[str]) -> str:
        tag = match.group("tag")
        opening, closing = _DELIMITERS[tag]
        tex = html.unescape(match.group("tex")).strip()
        if not (tex.startswith(opening) and tex.endswith(closing)):
            raise ValueError(f"a formula without its {opening} {closing} delimiters: {tex!r}")
        return to_mathml(tex[len(opening) : -len(closing)], display=tag == "div")

    return _FORMULA.sub(replace, page_html)


def on_page_content(page_html: str, page: Any, config: Any, files: Any) -> str:
    """Replace the page's formulas by MathML (module docstring)."""
    try:
        return math_to_mathml(page_html)
    except ValueError as error:
        raise ValueError(f"{page.file.src_path}: {error}") from error

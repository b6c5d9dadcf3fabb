"""griffe extension for the API pages: the docstrings' Sphinx roles as Markdown code.

The docstrings are numpy style and use reStructuredText roles (``:class:`~cvtlab.model.Model```,
``:func:`cvtlab.metrics.run_metrics```) so that they read well in ``help()``; mkdocstrings
renders Markdown, where a role would show as typed. This turns each role into inline code
(``~`` keeps the last name only, as Sphinx does) and an RST literal-block marker ``::`` at
the end of a line into ``:``; the indented block after it is a Markdown code block already.
"""

from __future__ import annotations

import re

from griffe import Extension

ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|exc|obj|const):`(~?)([^`]+)`")
LITERAL = re.compile(r"(?<=\S)::$", re.MULTILINE)


def markdown(text: str) -> str:
    def code(match):
        target = match.group(2).strip()
        if match.group(1):
            target = target.rsplit(".", 1)[-1]
        return f"`{target}`"

    return LITERAL.sub(":", ROLE.sub(code, text))


class SphinxRoles(Extension):
    """Rewrite every docstring as it is loaded."""

    def on_instance(self, *, node, obj, agent, **kwargs) -> None:
        if obj.docstring is not None:
            obj.docstring.value = markdown(obj.docstring.value)

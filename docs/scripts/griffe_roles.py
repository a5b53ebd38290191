"""A griffe extension: the docstrings' Sphinx roles as optional cross-references.

The package's docstrings write references as Sphinx roles (:class:`~multilift.x.Y`,
:func:`name`). mkdocstrings reads Markdown, so this extension rewrites each role, when
griffe loads the docstring, into an *optional* mkdocs-autorefs reference: a link where
the target is documented on the site, plain code where it is not (a private helper, a
name relative to its module), so that ``mkdocs build --strict`` fails only on the
Markdown references ([title][identifier]) that are actually broken.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

#: :role:`target`, :role:`~target` or :role:`title <target>`.
ROLE = re.compile(r":(?:class|func|meth|mod|attr|data|obj|exc):`(~?)([^`<]*?)\s*(?:<([^`>]+)>)?`")


def roles_to_autorefs(text: str, module: str | None = None) -> str:
    """Replace the Sphinx roles of ``text`` by optional autorefs.

    Args:
        text: Markdown with Sphinx roles.
        module: The dotted module the text belongs to: a target not starting with
            ``multilift.`` is looked up relative to it.

    Returns:
        The text with each role as ``<autoref optional identifier=...>`` around inline code.
    """

    def replace(match: re.Match[str]) -> str:
        tilde, first, explicit = match.groups()
        target = (explicit or first).strip().lstrip(".")
        title = first.strip() if explicit else target.rsplit(".", 1)[-1] if tilde else target
        if module and not target.startswith("multilift."):
            target = f"{module}.{target}"
        return f'<autoref optional identifier="{target}"><code>{title}</code></autoref>'

    return ROLE.sub(replace, text)


class SphinxRoles(griffe.Extension):
    """Rewrite each loaded object's docstring (see :func:`roles_to_autorefs`)."""

    def on_object(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        """Rewrite ``obj``'s docstring in place."""
        if obj.docstring is not None:
            module = obj.module.path if not obj.is_module else obj.path
            obj.docstring.value = roles_to_autorefs(obj.docstring.value, module)

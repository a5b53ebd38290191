"""Generate the site's reference pages; run by mkdocs-gen-files during ``mkdocs build``.

Nothing generated here is written into the checkout (mkdocs-gen-files keeps the pages in
memory), except an env picture that is missing, which :mod:`render_envs` renders.

- ``envs/<ID>.md``: one page per registered multilift id, from its env class's
  docstring (Description, Action Space, Observation Space, Rewards, Starting State,
  Episode End, ...), its picture (``docs/assets/envs/``) and, where the env has
  ``observation_layout()``, the table of the observation's named entries.
- ``api/<package>.md``: the mkdocstrings reference of each public package.
- ``results/<name>.md``: one page per results folder under ``docs/results/data/``
  (a ``results.json`` written by ``multilift bench``, as tables of mean +- std, or a
  ``table.json`` written by a ``benchmarks/*.py`` script with ``--save``; and a
  ``page.yaml`` with the title, a short text and, for a bench file, the command that
  reproduces it).
- ``policies/<RUN>.md``: one page per committed policy under ``training/policies/``, from
  its ``results.json`` and ``run.json`` (the training config and the bench command).
- ``SUMMARY.md``: the site's navigation (mkdocs-literate-nav), with the committed pages:
  the guides, ``results/measured.md`` (the index of the results pages, no measured
  number of its own) and the glossary.
"""

from __future__ import annotations

import importlib
import inspect
import math
import sys
from pathlib import Path

import mkdocs_gen_files

DOCS = Path(__file__).resolve().parents[1]
POLICIES = DOCS.parent / "training" / "policies"
sys.path.insert(0, str(DOCS / "scripts"))

from griffe_roles import roles_to_autorefs  # noqa: E402
from render_envs import ASSETS, env_ids, picture_name  # noqa: E402
from results_pages import policy_page, results_page  # noqa: E402

#: The guides, in reading order (file under docs/guides/, title in the navigation).
GUIDES = [
    ("getting-started.md", "Getting started"),
    ("systems.md", "Systems, controllers and scenarios"),
    ("training.md", "Training"),
    ("benchmarking.md", "Benchmarking"),
    ("multi-agent.md", "Multi-agent (PettingZoo)"),
    ("ray.md", "Scale-out on Ray"),
    ("analytic.md", "The analytic backend"),
    ("export.md", "Exporting a policy (ONNX)"),
]
#: Public packages with an API page (dotted name under multilift).
API_PACKAGES = ["envs", "controllers", "evaluation", "training", "configs"]


def env_class(env_id: str) -> type:
    """The env class behind a registered id (its lazy string entry point, imported)."""
    import gymnasium

    entry_point = gymnasium.spec(env_id).entry_point
    if not isinstance(entry_point, str):
        return entry_point  # type: ignore[return-value]
    module, name = entry_point.split(":")
    return getattr(importlib.import_module(module), name)


def observation_table(env_id: str) -> list[str]:
    """Markdown rows of the default env's observation layout, or [] without one."""
    import gymnasium

    env = gymnasium.make(env_id)
    try:
        layout_of = getattr(env.unwrapped, "observation_layout", None)
        if layout_of is None:
            return []
        layout = layout_of()
        rows = ["| offset | size | name | what | owner | unit | scale | bound |",
                "|--:|--:|---|---|---|---|--:|--:|"]
        for e in layout.entries:
            bound = "inf" if math.isinf(e.bound) else f"{e.bound:.4g}"
            rows.append(f"| {int(layout.indices(e.name)[0])} | {e.size} | `{e.name}` | "
                        f"{e.description} | {e.owner} | {e.unit} | {e.scale:.4g} | {bound} |")
        return ["## Observation entries", "",
                f"With the default arguments: {layout.size} float32 values, in this order "
                "(`env.unwrapped.observation_layout()`, `describe_observation()`).", "",
                *rows, ""]
    finally:
        env.close()


def env_page(env_id: str) -> str:
    """The Markdown page of one env id."""
    cls = env_class(env_id)
    doc = inspect.cleandoc(cls.__doc__ or "")
    summary, _, body = doc.partition("\n")
    picture = ASSETS / picture_name(env_id)
    if not picture.exists():
        import render_envs

        try:
            render_envs.main([env_id])  # needs OpenGL (EGL or OSMesa)
        except RuntimeError as error:
            raise RuntimeError(
                f"{env_id} has no picture ({picture.relative_to(DOCS.parent)}) and none can be "
                f"rendered here: run `python docs/scripts/render_envs.py {env_id}` where "
                f"OpenGL works and commit the PNG ({error})") from error
    lines = [f"# {env_id}", "", summary, "",
             f"![{env_id}, rendered headless by docs/scripts/render_envs.py]"
             f"(../assets/envs/{picture_name(env_id)})", "",
             f"```python\nimport gymnasium as gym\nimport multilift\n\n"
             f'env = gym.make("{env_id}", render_mode="rgb_array")\n```', "",
             f"Class `{cls.__module__}.{cls.__qualname__}`"
             f" ([API](../api/envs.md#{cls.__module__}.{cls.__qualname__})).", "",
             roles_to_autorefs(body.strip(), cls.__module__), "",
             *observation_table(env_id)]
    return "\n".join(lines)


def api_page(package: str) -> str:
    """The mkdocstrings page of ``multilift.<package>`` and its modules."""
    return f"# multilift.{package}\n\n::: multilift.{package}\n"


def main() -> None:
    """Write every generated page and the navigation."""
    nav = ["* [Home](index.md)", "* Guides"]
    nav += [f"    * [{title}](guides/{name})" for name, title in GUIDES]
    nav.append("* Environments")
    for env_id in env_ids():
        path = f"envs/{env_id.split('/', 1)[1]}.md"
        with mkdocs_gen_files.open(path, "w") as f:
            f.write(env_page(env_id))
        nav.append(f"    * [{env_id}]({path})")
    nav.append("* Results")
    nav.append("    * [Measured results](results/measured.md)")
    for folder in sorted(p for p in (DOCS / "results" / "data").iterdir() if p.is_dir()):
        title, text = results_page(folder)
        with mkdocs_gen_files.open(f"results/{folder.name}.md", "w") as f:
            f.write(text)
        nav.append(f"    * [{title}](results/{folder.name}.md)")
    nav.append("* Committed policies")
    for folder in sorted(p for p in POLICIES.iterdir() if (p / "results.json").is_file()):
        title, text = policy_page(folder)
        with mkdocs_gen_files.open(f"policies/{folder.name}.md", "w") as f:
            f.write(text)
        nav.append(f"    * [{folder.name}](policies/{folder.name}.md)")
    nav.append("* API reference")
    for package in API_PACKAGES:
        with mkdocs_gen_files.open(f"api/{package}.md", "w") as f:
            f.write(api_page(package))
        nav.append(f"    * [multilift.{package}](api/{package}.md)")
    nav.append("* [Glossary](glossary.md)")
    with mkdocs_gen_files.open("SUMMARY.md", "w") as f:
        f.write("\n".join(nav) + "\n")


main()

"""The model's factor graph as Graphviz DOT or Mermaid text, and a matplotlib drawing.

Nodes are variables (``level.var``); an edge ``u -> v`` means u is a parent of v in v's transition, likelihood,
policy, initial prior (p(s_0 | c_0), p(a_0 | c_0)) or link. Edges from the previous tick (transitions) are dashed;
descending context edges join the upper level's action to the lower level's conditionals that use it (including a
context-dependent initial state or action prior).
"""

from __future__ import annotations

from aihgm.model.links import Ascending


def edges(model) -> list[tuple[str, str, str]]:
    """(parent, child, kind) with nodes ``"level.var"``; kind in transition/likelihood/policy/initial/descending/ascending.

    An initial prior's scope is the descending context, so its edges are ``"descending"``.
    """
    out = []
    for i, lv in enumerate(model.levels):
        L = lv.name
        ctx = model.context_specs[L]
        link = model.descending_into(L)

        def node(p):
            if p in ctx:
                return f"{link.source}.{p}" if link.fn is None else f"{L}.{p}"
            return f"{L}.{p}"

        roles = (("transitions", "transition"), ("likelihoods", "likelihood"), ("policies", "policy"),
                 ("initial_states", "initial"), ("initial_actions", "initial"))
        for role, kind in roles:
            for var, cond in getattr(lv, role).items():
                for p in cond.parents:
                    out.append((node(p), f"{L}.{var}", "descending" if p in ctx else kind))
        if link is not None and link.fn is not None:
            for p in ctx:
                for a in model.level(link.source).actions:
                    out.append((f"{link.source}.{a.name}", f"{L}.{p}", "descending"))
    for link in model.links:
        if isinstance(link, Ascending):
            for p in link.conditional.parents:
                out.append((f"{link.source}.{p}", f"{link.target}.{link.modality}", "ascending"))
    return list(dict.fromkeys(out))


def _nodes(model):
    for lv in model.levels:
        kinds = [("state", lv.states), ("modality", lv.sees), ("action", lv.actions)]
        link = model.descending_into(lv.name)
        if link is not None and link.fn is not None:
            kinds.append(("context", tuple(model.context_specs[lv.name].values())))
        yield lv, [(k, v) for k, vs in kinds for v in vs]


def to_dot(model) -> str:
    shapes = {"state": "ellipse", "modality": "box", "action": "diamond", "context": "hexagon"}
    lines = ["digraph model {", "  rankdir=BT;"]
    for lv, nodes in _nodes(model):
        lines.append(f'  subgraph "cluster_{lv.name}" {{ label="{lv.name} (period {lv.period})";')
        for kind, v in nodes:
            lines.append(f'    "{lv.name}.{v.name}" [label="{v.name}", shape={shapes[kind]}];')
        lines.append("  }")
    for u, v, kind in edges(model):
        style = {"transition": "dashed", "initial": "dotted", "descending": "bold", "ascending": "bold"}.get(kind, "solid")
        lines.append(f'  "{u}" -> "{v}" [style={style}, label="{kind}"];')
    lines.append("}")
    return "\n".join(lines)


def to_mermaid(model) -> str:
    ids = {}

    def nid(name):
        return ids.setdefault(name, f"n{len(ids)}")

    brackets = {"state": ("((", "))"), "modality": ("[", "]"), "action": ("{", "}"), "context": ("{{", "}}")}
    lines = ["flowchart BT"]
    for lv, nodes in reversed(list(_nodes(model))):
        lines.append(f'  subgraph {lv.name}["{lv.name} (period {lv.period})"]')
        for kind, v in nodes:
            a, b = brackets[kind]
            lines.append(f'    {nid(lv.name + "." + v.name)}{a}"{v.name}"{b}')
        lines.append("  end")
    for u, v, kind in edges(model):
        arrow = "-.->" if kind == "transition" else ("==>" if kind in ("descending", "ascending") else "-->")
        lines.append(f"  {nid(u)} {arrow}|{kind}| {nid(v)}")
    return "\n".join(lines)


def draw(model, ax=None):
    """Draw the factor graph with matplotlib: one row per level (slowest on top)."""
    import matplotlib.pyplot as plt

    rows = list(_nodes(model))
    half = max((len(nodes) - 1) / 2 for _, nodes in rows) if rows else 0.0  # the widest row's half-width
    if ax is None:
        _, ax = plt.subplots(figsize=(max(8.0, 1.3 * (2 * half + 4)), 1.8 * len(model.levels) + 1))
    pos, colours = {}, {"state": "#9ecae1", "modality": "#fdd0a2", "action": "#a1d99b", "context": "#dadaeb"}
    for row, (lv, nodes) in enumerate(rows):
        for col, (kind, v) in enumerate(nodes):
            x, y = col - (len(nodes) - 1) / 2, 2.0 * row
            pos[f"{lv.name}.{v.name}"] = (x, y)
            ax.text(x, y, v.name, ha="center", va="center", fontsize=9,
                    bbox=dict(boxstyle="round" if kind != "modality" else "square", fc=colours[kind]))
        ax.text(-half - 2.2, 2.0 * row, f"{lv.name}\nperiod {lv.period}", ha="left", va="center", fontsize=10,
                weight="bold")
    styles = {"transition": ("grey", "--"), "likelihood": ("black", "-"), "policy": ("green", "-"), "initial": ("grey", ":"),
              "descending": ("purple", "-"), "ascending": ("orange", "-")}
    for u, v, kind in edges(model):
        (x0, y0), (x1, y1) = pos[u], pos[v]
        colour, ls = styles[kind]
        rad = 0.4 if u == v or y0 == y1 else 0.1
        if u == v:
            x1, y1 = x0 + 0.25, y0 + 0.25
        ax.annotate("", (x1, y1), (x0, y0), arrowprops=dict(arrowstyle="->", color=colour, ls=ls,
                    connectionstyle=f"arc3,rad={rad}", shrinkA=12, shrinkB=12))
    ax.set_xlim(-half - 2.4, half + 1.0)
    ax.set_ylim(-1, 2.0 * len(model.levels) - 1)
    ax.axis("off")
    return ax

"""A text table of a model: levels, rates, factors, modalities, links and parameter counts."""

from __future__ import annotations

from aihgm.model.links import Ascending


def _short(spec) -> str:
    return f"{spec.name}[{spec.n}]" if spec.kind == "categorical" else f"{spec.name}(R^{spec.dim})"


def summary(model, dt: float | None = None) -> str:
    """Return the summary table as a string (``dt``: seconds per fast tick, to print rates in Hz)."""
    rows = []
    for lv, stride in zip(model.levels, model.strides):
        rate = f"1/{stride} tick" if dt is None else f"{1.0 / (dt * stride):g} Hz"
        link = model.descending_into(lv.name)
        rows.append(
            [
                lv.name,
                str(lv.period),
                rate,
                ", ".join(_short(f) for f in lv.states),
                ", ".join(_short(a) for a in lv.actions) or "-",
                ", ".join(_short(m) for m in lv.sees) or "-",
                ", ".join(sorted(model.context_specs[lv.name])) + (f" <- {link.source}" if link else "") or "-",
                str(model.parameter_count(lv.name)),
            ]
        )
    head = ["level", "period", "rate", "states", "actions", "sees", "context", "params"]
    widths = [max(len(r[j]) for r in rows + [head]) for j in range(len(head))]
    line = lambda r: "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip()  # noqa: E731
    out = [f"HierarchicalModel: {len(model.levels)} levels (fastest first)", line(head),
           line(["-" * w for w in widths])]
    out += [line(r) for r in reversed(rows)]
    out.append("links:")
    if not model.links:
        out.append("  (none)")
    for link in model.links:
        if isinstance(link, Ascending):
            out.append(
                f"  {link.name}  ascending: {link.source} states -> {link.target} modality '{link.modality}'"
                f" ({type(link.conditional).__name__})"
            )
        else:
            names = ", ".join(sorted(model.context_specs[link.target]))
            out.append(f"  {link.name}  descending: {link.source} actions -> {link.target} context ({names}), held "
                       f"{model.level(link.source).period} ticks")
    total = sum(model.parameter_count(lv.name) for lv in model.levels) + model.parameter_count(None)
    out.append(f"parameters: {total}   named parts: {len(model.parts())}")
    return "\n".join(out)

"""Helpers shared by the report sections (report_*.py)."""


def intervals(stamps, flags, end):
    """[(start, end)] where flags is true, each flag holding from its stamp to the next."""
    out, start = [], None
    for t, f in zip(stamps, flags):
        if f and start is None:
            start = t
        elif not f and start is not None:
            out.append((start, t))
            start = None
    if start is not None:
        out.append((start, end))
    return out

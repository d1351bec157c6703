#!/usr/bin/env python3
"""Draws a value model's learning curve as an SVG, from the stored checkpoint
matches (`tabula models --checkpoints NAME --json`): the Elo difference against
each fixed opponent (random; alpha-beta with the material evaluation at depths 2
and 4) at every checkpoint, with its 95% error bar. A score of 0% or 100% has no
finite Elo; it is drawn at the plot's edge with an open marker.

    build/tabula models --checkpoints cn --json | scripts/plot_learning_curve.py > docs/curve.svg
"""
import json
import sys

W, H = 720, 420
LEFT, RIGHT, TOP, BOTTOM = 70, 170, 40, 60
ELO_MIN, ELO_MAX = -800, 800
COLOURS = {"random": "#2a9d8f", "alphabeta-2": "#e9c46a", "alphabeta-4": "#e76f51"}


def main():
    rows = json.load(sys.stdin)
    points = {}
    max_games = max([r["games"] for r in rows] + [1])
    for r in rows:
        ev = r.get("evaluation") or {}
        for name, m in (ev.get("vs") or {}).items():
            points.setdefault(name, []).append((r["games"], m))
    pw, ph = W - LEFT - RIGHT, H - TOP - BOTTOM

    def x(g):
        return LEFT + pw * g / max_games

    def y(elo):
        elo = max(ELO_MIN, min(ELO_MAX, elo))
        return TOP + ph * (ELO_MAX - elo) / (ELO_MAX - ELO_MIN)

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" '
           f'font-family="sans-serif" font-size="12">',
           f'<rect width="{W}" height="{H}" fill="white"/>',
           f'<text x="{LEFT}" y="22" font-size="14">Learning curve: Elo of each checkpoint '
           f'against the fixed opponents (95% error bars)</text>']
    for elo in range(ELO_MIN, ELO_MAX + 1, 200):
        out.append(f'<line x1="{LEFT}" x2="{LEFT + pw}" y1="{y(elo):.1f}" y2="{y(elo):.1f}" '
                   f'stroke="{"#888" if elo == 0 else "#ddd"}"/>')
        out.append(f'<text x="{LEFT - 8}" y="{y(elo) + 4:.1f}" text-anchor="end">{elo:+d}</text>')
    for i in range(6):
        g = max_games * i / 5
        out.append(f'<text x="{x(g):.1f}" y="{TOP + ph + 18}" text-anchor="middle">{int(g):,}</text>')
    out.append(f'<text x="{LEFT + pw / 2}" y="{H - 18}" text-anchor="middle">self-play games</text>')
    out.append(f'<text x="18" y="{TOP + ph / 2}" transform="rotate(-90 18 {TOP + ph / 2})" '
               f'text-anchor="middle">Elo difference</text>')
    for k, (name, series) in enumerate(sorted(points.items())):
        colour = COLOURS.get(name, "#264653")
        path = []
        for g, m in series:
            if m.get("elo") is not None:
                elo = m["elo"]
            else:
                elo = ELO_MAX if m["score"] > 0.5 else ELO_MIN
            path.append(f'{x(g):.1f},{y(elo):.1f}')
            if m.get("elo") is not None and m.get("elo_error") is not None:
                e = m["elo_error"]
                out.append(f'<line x1="{x(g):.1f}" x2="{x(g):.1f}" y1="{y(elo - e):.1f}" '
                           f'y2="{y(elo + e):.1f}" stroke="{colour}" stroke-opacity="0.5"/>')
            fill = colour if m.get("elo") is not None else "white"
            out.append(f'<circle cx="{x(g):.1f}" cy="{y(elo):.1f}" r="3.5" fill="{fill}" '
                       f'stroke="{colour}"><title>{name} at {g} games: score '
                       f'{100 * m["score"]:.1f}%</title></circle>')
        out.append(f'<polyline points="{" ".join(path)}" fill="none" stroke="{colour}" '
                   f'stroke-width="2"/>')
        ly = TOP + 20 + 22 * k
        out.append(f'<line x1="{LEFT + pw + 16}" x2="{LEFT + pw + 40}" y1="{ly}" y2="{ly}" '
                   f'stroke="{colour}" stroke-width="2"/>')
        out.append(f'<text x="{LEFT + pw + 46}" y="{ly + 4}">vs {name}</text>')
    out.append('</svg>')
    print("\n".join(out))


if __name__ == "__main__":
    main()

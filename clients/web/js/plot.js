// Line plots in SVG: several series over a shared x axis (episodes or games
// trained), with the axes' ranges and a legend. Used by the training page.
const NS = "http://www.w3.org/2000/svg";

const node = (name, attributes = {}, text) => {
  const element = document.createElementNS(NS, name);
  for (const [key, value] of Object.entries(attributes)) element.setAttribute(key, value);
  if (text !== undefined) element.textContent = text;
  return element;
};

const tick = (v) => (Math.abs(v) >= 1000 ? `${Number((v / 1000).toPrecision(3))}k` : String(Number(v.toPrecision(3))));

// series: [{label, points: [[x, y], ...]}]; yRange [low, high] or null (from the data);
// xMax: where the x axis ends at least (a running training's target).
export function linePlot(container, { series, xLabel, yRange = null, label, xMax = 1 }) {
  const width = 520, height = 220, left = 48, right = 10, top = 10, bottom = 40;
  const all = series.flatMap((s) => s.points);
  const svg = node("svg", { viewBox: `0 0 ${width} ${height}`, role: "img", "aria-label": label, class: "plot" });
  if (all.length === 0) {
    svg.append(node("text", { x: width / 2, y: height / 2, class: "axis", "text-anchor": "middle" }, "no data yet"));
    container.replaceChildren(svg);
    return;
  }
  const xs = all.map(([x]) => x), ys = all.map(([, y]) => y);
  const x0 = Math.min(...xs, 0), x1 = Math.max(...xs, xMax);
  let [y0, y1] = yRange ?? [Math.min(...ys), Math.max(...ys)];
  if (y1 === y0) { y0 -= 1; y1 += 1; }
  const X = (x) => left + ((width - left - right) * (x - x0)) / (x1 - x0 || 1);
  const Y = (y) => top + ((height - top - bottom) * (y1 - y)) / (y1 - y0);
  svg.append(
    node("line", { class: "frame", x1: left, x2: width - right, y1: height - bottom, y2: height - bottom }),
    node("line", { class: "frame", x1: left, x2: left, y1: top, y2: height - bottom }),
    node("text", { class: "axis", x: left - 4, y: Y(y1) + 4, "text-anchor": "end" }, tick(y1)),
    node("text", { class: "axis", x: left - 4, y: Y(y0) + 4, "text-anchor": "end" }, tick(y0)),
    node("text", { class: "axis", x: left, y: height - bottom + 14, "text-anchor": "middle" }, tick(x0)),
    node("text", { class: "axis", x: width - right, y: height - bottom + 14, "text-anchor": "end" }, tick(x1)),
    node("text", { class: "axis", x: (left + width) / 2, y: height - bottom + 14, "text-anchor": "middle" }, xLabel),
  );
  if (y0 < 0 && y1 > 0) svg.append(node("line", { class: "zero", x1: left, x2: width - right, y1: Y(0), y2: Y(0) }));
  let legendX = left + 10;
  series.forEach((s, i) => {
    const points = s.points.map(([x, y]) => `${X(x).toFixed(1)},${Y(y).toFixed(1)}`).join(" ");
    svg.append(node("polyline", { class: `series series-${i}`, points, "data-label": s.label, "data-points": String(s.points.length) }));
    for (const [x, y] of s.points) svg.append(node("circle", { class: `dot series-${i}`, cx: X(x).toFixed(1), cy: Y(y).toFixed(1), r: 2.5 }));
    svg.append(node("rect", { class: `swatch series-${i}`, x: legendX, y: height - 14, width: 12, height: 4 }),
      node("text", { class: "legend", x: legendX + 16, y: height - 9 }, s.label));
    legendX += 16 + 6.2 * s.label.length + 18;
  });
  container.replaceChildren(svg);
}

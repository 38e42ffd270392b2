// Inline SVG, shared by the charts, the graph's floor plan and the Bench page.

const NS = "http://www.w3.org/2000/svg";

// A new SVG element `name` with `attrs`, appended to `parent` when given.
export function svgEl(name, attrs, parent) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

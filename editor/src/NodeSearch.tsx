// The node search (Space, right-click, or a wire dropped on empty canvas): every node type by
// Unity name, file name, synonym and category, plus the project's sub graphs.

import { useEffect, useMemo, useRef, useState } from "react";
import { addNode, relativePath, toast, useEditor } from "./store";
import { api, Json, NodeType } from "./api";

export interface SearchRequest {
  screen: [number, number];
  flow: [number, number];
  /** A wire dragged from this port: only nodes with a port on the other side, connected after. */
  from: { node: string; port: string; output: boolean } | null;
}

interface Entry {
  type: string;
  label: string;
  category: string;
  search: string;
  create: () => { type: string; [k: string]: Json };
  inputs: string[];
  outputs: string[];
}

// Other names users type for a node (Unity's search also matches these).
const SYNONYMS: { [name: string]: string } = {
  Multiply: "times product mul *",
  Add: "plus sum +",
  Subtract: "minus difference -",
  Divide: "quotient /",
  Lerp: "mix interpolate blend",
  FresnelEffect: "rim",
  SampleTexture2D: "texture tex2d sample",
  SampleTexture2DLOD: "texture lod sample",
  DotProduct: "dot",
  CrossProduct: "cross",
  Float: "constant number scalar value",
  Vector4: "vec4 constant",
  Vector3: "vec3 constant",
  Vector2: "vec2 constant",
  Color: "colour rgb rgba",
  ColorspaceConversion: "colourspace hsv rgb linear",
  Saturate: "clamp01",
  Maximum: "max",
  Minimum: "min",
  Power: "pow exponent",
  Absolute: "abs",
  SquareRoot: "sqrt",
};

export function NodeSearch(props: {
  request: SearchRequest;
  onClose: () => void;
  onConnect: (from: string, to: string) => Promise<boolean>;
}) {
  const library = useEditor((s) => s.library);
  const project = useEditor((s) => s.project);
  const path = useEditor((s) => s.path);
  const [query, setQuery] = useState("");
  const [index, setIndex] = useState(0);
  const input = useRef<HTMLInputElement>(null);
  useEffect(() => input.current?.focus(), []);
  // For a dragged wire: the node types with a port that takes it, and that port (the server
  // answers with the compiler's type rules).
  const [compatible, setCompatible] = useState<Map<string, string> | null>(null);
  useEffect(() => {
    const from = props.request.from;
    const s = useEditor.getState();
    if (!from || !s.path || !s.doc) return;
    const ref = `${from.node}.${from.port}`;
    api
      .compatible(s.path, s.doc, from.output ? ref : null, from.output ? null : ref)
      .then((list) => setCompatible(new Map(list.map((c) => [c.type, c.port]))))
      .catch((e: unknown) => toast(e instanceof Error ? e.message : String(e), "error"));
  }, [props.request.from]);

  const entries: Entry[] = useMemo(() => {
    const out: Entry[] = [];
    for (const n of library?.nodes ?? []) {
      if (n.special && n.name !== "SubGraph" && n.name !== "CustomFunction") continue;
      if (n.name === "SubGraph") continue;
      out.push(entryOf(n));
    }
    for (const sub of project?.subgraphs ?? []) {
      if (!path) continue;
      const rel = relativePath(path, sub);
      const name = sub.split("/").pop()!.replace(/\.subgraph\.json$/, "");
      out.push({
        type: "SubGraph",
        label: name,
        category: "Sub Graph",
        search: `${name} ${sub} sub graph subgraph`.toLowerCase(),
        create: () => ({ type: "SubGraph", graph: rel }),
        inputs: ["*"],
        outputs: ["*"],
      });
    }
    return out;
  }, [library, project, path]);

  const from = props.request.from;
  const words = query.toLowerCase().split(/\s+/).filter(Boolean);
  const shown = entries
    .filter((e) => !from || (compatible !== null && compatible.has(e.type)))
    .filter((e) => words.every((w) => e.search.includes(w)))
    .slice(0, 60);

  const choose = async (e: Entry | undefined) => {
    if (!e) return;
    props.onClose();
    const id = addNode(e.create(), props.request.flow);
    if (!from) return;
    // Connect the wire to the first port of the new node the compiler accepts.
    const p = compatible?.get(e.type);
    if (!p) return;
    if (from.output) await props.onConnect(`${from.node}.${from.port}`, `${id}.${p}`);
    else await props.onConnect(`${id}.${p}`, `${from.node}.${from.port}`);
  };

  const [x, y] = props.request.screen;
  return (
    <div className="search-backdrop" onMouseDown={props.onClose}>
      <div
        className="search"
        style={{ left: Math.min(x, window.innerWidth - 340), top: Math.min(y, window.innerHeight - 420) }}
        onMouseDown={(e) => e.stopPropagation()}
      >
        <input
          ref={input}
          className="search-input"
          placeholder={from ? `nodes to connect to ${from.node}.${from.port}` : "search nodes"}
          value={query}
          onChange={(e) => {
            setQuery(e.target.value);
            setIndex(0);
          }}
          onKeyDown={(e) => {
            e.stopPropagation();
            if (e.key === "Escape") props.onClose();
            if (e.key === "ArrowDown") setIndex((i) => Math.min(i + 1, shown.length - 1));
            if (e.key === "ArrowUp") setIndex((i) => Math.max(i - 1, 0));
            if (e.key === "Enter") void choose(shown[index]);
          }}
        />
        <ul className="search-list">
          {shown.map((e, i) => (
            <li
              key={e.category + e.label}
              className={i === index ? "active" : ""}
              onMouseEnter={() => setIndex(i)}
              onClick={() => void choose(e)}
            >
              <span>{e.label}</span>
              <span className="muted">{e.category}</span>
            </li>
          ))}
          {shown.length === 0 && <li className="muted">no node matches</li>}
        </ul>
      </div>
    </div>
  );
}

function entryOf(n: NodeType): Entry {
  const create = (): { type: string; [k: string]: Json } =>
    n.name === "CustomFunction"
      ? {
          type: "CustomFunction",
          mode: "inline",
          function: "custom_function",
          body: "*Out = In * 2.0;",
          input_ports: [{ name: "In", type: "vector3" }],
          output_ports: [{ name: "Out", type: "vector3" }],
        }
      : { type: n.name };
  return {
    type: n.name,
    label: n.unity_name,
    category: n.category,
    search: `${n.unity_name} ${n.name} ${n.category} ${SYNONYMS[n.name] ?? ""}`.toLowerCase(),
    create,
    inputs: n.name === "CustomFunction" ? ["*"] : n.inputs.map((p) => p.name),
    outputs: n.name === "CustomFunction" ? ["*"] : n.outputs.map((p) => p.name),
  };
}

// The side panels: blackboard (properties and keywords), inspector (node and graph settings),
// main preview, problems, and the generated code.

import { useEffect, useMemo, useRef, useState } from "react";
import { useShallow } from "zustand/react/shallow";
import { api, CompileResult, GraphDoc, Json, Keyword, Property, previewUrl } from "./api";
import { ColorField, NumberField, ValueFields } from "./GraphNode";
import { DEFAULT_VIEW, edit, findNode, joinPath, MainView, relativePath, toast, useEditor } from "./store";
import { mainPreviewNow, previewsNow } from "./sync";

const PROPERTY_TYPES = ["float", "color", "vector2", "vector3", "vector4", "texture2d", "cubemap", "sampler"];

function defaultFor(type: string): Json {
  switch (type) {
    case "float":
      return 0;
    case "color":
      return [1, 1, 1, 1];
    case "vector2":
      return [0, 0];
    case "vector3":
      return [0, 0, 0];
    case "vector4":
      return [0, 0, 0, 0];
    case "texture2d":
    case "cubemap":
      return "white";
    default:
      return null;
  }
}

function TextField(props: { value: string; onCommit: (v: string) => void; className?: string; placeholder?: string }) {
  const [text, setText] = useState(props.value);
  useEffect(() => setText(props.value), [props.value]);
  return (
    <input
      className={props.className ?? "text"}
      value={text}
      placeholder={props.placeholder}
      onChange={(e) => setText(e.target.value)}
      onBlur={() => text !== props.value && props.onCommit(text)}
      onKeyDown={(e) => {
        if (e.key === "Enter") (e.target as HTMLInputElement).blur();
        e.stopPropagation();
      }}
    />
  );
}

function Row(props: { label: string; children: React.ReactNode }) {
  return (
    <label className="row">
      <span className="row-label">{props.label}</span>
      <span className="row-value">{props.children}</span>
    </label>
  );
}

function Select(props: { value: string; options: string[]; onChange: (v: string) => void }) {
  return (
    <select value={props.value} onChange={(e) => props.onChange(e.target.value)}>
      {props.options.map((o) => (
        <option key={o} value={o}>
          {o}
        </option>
      ))}
    </select>
  );
}

/** Renames a reference everywhere it is used (Property and Keyword nodes). */
function renameReference(kind: "property" | "keyword", from: string, to: string) {
  edit((d) => {
    const list = (kind === "property" ? d.properties : d.keywords) ?? [];
    const item = list.find((p) => p.reference === from);
    if (item) item.reference = to;
    for (const n of d.nodes) {
      if (kind === "property" && n.type === "Property" && n.property === from) n.property = to;
      if (kind === "keyword" && n.type === "Keyword" && n.keyword === from) n.keyword = to;
    }
  });
}

function move<T>(list: T[], i: number, by: number): T[] {
  const j = i + by;
  if (j < 0 || j >= list.length) return list;
  const out = [...list];
  [out[i], out[j]] = [out[j], out[i]];
  return out;
}

export function Blackboard() {
  // The parts of the document the blackboard shows: editing a node's constant changes none of
  // them, so it does not re-render then.
  const doc = useEditor(
    useShallow((s) =>
      s.doc ? { name: s.doc.name, kind: s.doc.kind, properties: s.doc.properties, keywords: s.doc.keywords } : null,
    ),
  );
  const check = useEditor((s) => s.check);
  const [open, setOpen] = useState<string | null>(null);
  if (!doc) return null;
  const sub = doc.kind === "subgraph";
  const properties = doc.properties ?? [];
  const keywords = doc.keywords ?? [];
  const refError = (r: string) => check?.errors.find((e) => e.port === r && e.node === null);

  const dragStart = (kind: "property" | "keyword", reference: string) => (e: React.DragEvent) => {
    e.dataTransfer.setData("application/x-penumbra-blackboard", JSON.stringify({ kind, reference }));
  };

  const setProp = (i: number, key: string, value: Json | undefined) =>
    edit((d) => {
      const p = d.properties![i];
      if (value === undefined) delete p[key];
      else p[key] = value;
    });
  const setKw = (i: number, key: string, value: Json | undefined) =>
    edit((d) => {
      const k = d.keywords![i];
      if (value === undefined) delete k[key];
      else k[key] = value;
    });

  return (
    <div className="panel blackboard">
      <h3>{doc.name ?? "Graph"}</h3>
      <div className="muted small">{sub ? "Sub Graph" : `${doc.kind} shader`} · drag an item onto the canvas</div>
      {!sub && (
        <>
          <div className="section-head">
            <span>Properties</span>
            <select
              value=""
              title="add a property"
              onChange={(e) => {
                const type = e.target.value;
                edit((d) => {
                  d.properties = d.properties ?? [];
                  let n = d.properties.length + 1;
                  while (d.properties.some((p) => p.reference === `_Property${n}`)) n++;
                  const p: Property = { name: `Property ${n}`, reference: `_Property${n}`, type };
                  const def = defaultFor(type);
                  if (def !== null) p.default = def;
                  if (type === "sampler") {
                    p.filter = "linear";
                    p.wrap = "repeat";
                  }
                  d.properties.push(p);
                });
              }}
            >
              <option value="">+ add</option>
              {PROPERTY_TYPES.map((t) => (
                <option key={t} value={t}>
                  {t}
                </option>
              ))}
            </select>
          </div>
          {properties.map((p, i) => (
            <div className="bb-item" key={p.reference + i} data-reference={p.reference}>
              <div className="bb-line" draggable onDragStart={dragStart("property", p.reference)}>
                <button className="tiny" onClick={() => setOpen(open === p.reference ? null : p.reference)}>
                  {open === p.reference ? "▾" : "▸"}
                </button>
                <span className="bb-name">{p.name}</span>
                <span className="muted">{p.type}</span>
                <button className="tiny" title="move up" onClick={() => edit((d) => (d.properties = move(d.properties!, i, -1)))}>↑</button>
                <button className="tiny" title="move down" onClick={() => edit((d) => (d.properties = move(d.properties!, i, 1)))}>↓</button>
                <button
                  className="tiny"
                  title="delete"
                  onClick={() => edit((d) => void d.properties!.splice(i, 1))}
                >
                  ✕
                </button>
              </div>
              {refError(p.reference) && <div className="error small">{refError(p.reference)!.message}</div>}
              {open === p.reference && <PropertyFields p={p} i={i} set={setProp} />}
            </div>
          ))}
        </>
      )}
      {sub && <SubInputs />}
      <div className="section-head">
        <span>Keywords</span>
        <button
          className="tiny"
          onClick={() =>
            edit((d) => {
              d.keywords = d.keywords ?? [];
              let n = d.keywords.length + 1;
              while (d.keywords.some((k) => k.reference === `KEYWORD_${n}`)) n++;
              const k: Keyword = { name: `Keyword ${n}`, reference: `KEYWORD_${n}`, type: "boolean", definition: "shader_feature", default: false };
              d.keywords.push(k);
            })
          }
        >
          + add
        </button>
      </div>
      {keywords.map((k, i) => (
        <div className="bb-item" key={k.reference + i} data-reference={k.reference}>
          <div className="bb-line" draggable onDragStart={dragStart("keyword", k.reference)}>
            <button className="tiny" onClick={() => setOpen(open === k.reference ? null : k.reference)}>
              {open === k.reference ? "▾" : "▸"}
            </button>
            <span className="bb-name">{k.name}</span>
            <span className="muted">{k.reference}</span>
            <button className="tiny" onClick={() => edit((d) => (d.keywords = move(d.keywords!, i, -1)))}>↑</button>
            <button className="tiny" onClick={() => edit((d) => (d.keywords = move(d.keywords!, i, 1)))}>↓</button>
            <button className="tiny" onClick={() => edit((d) => void d.keywords!.splice(i, 1))}>✕</button>
          </div>
          {refError(k.reference) && <div className="error small">{refError(k.reference)!.message}</div>}
          {open === k.reference && (
            <div className="bb-fields">
              <Row label="Name"><TextField value={k.name} onCommit={(v) => setKw(i, "name", v)} /></Row>
              <Row label="Reference"><TextField value={k.reference} onCommit={(v) => renameReference("keyword", k.reference, v)} /></Row>
              <Row label="Definition">
                <Select value={k.definition ?? "shader_feature"} options={["shader_feature", "multi_compile"]} onChange={(v) => setKw(i, "definition", v)} />
              </Row>
              <Row label="Default"><input type="checkbox" checked={k.default ?? false} onChange={(e) => setKw(i, "default", e.target.checked)} /></Row>
              <Row label="Scope"><Select value={k.scope ?? "local"} options={["local", "global"]} onChange={(v) => setKw(i, "scope", v)} /></Row>
              <Row label="Stage"><Select value={k.stage ?? "all"} options={["all", "fragment"]} onChange={(v) => setKw(i, "stage", v)} /></Row>
            </div>
          )}
        </div>
      ))}
    </div>
  );
}

function PropertyFields(props: { p: Property; i: number; set: (i: number, key: string, v: Json | undefined) => void }) {
  const { p, i, set } = props;
  const project = useEditor((s) => s.project);
  const path = useEditor((s) => s.path);
  return (
    <div className="bb-fields">
      <Row label="Name"><TextField value={p.name} onCommit={(v) => set(i, "name", v)} /></Row>
      <Row label="Reference"><TextField value={p.reference} onCommit={(v) => renameReference("property", p.reference, v)} /></Row>
      <Row label="Type">
        <Select value={p.type} options={PROPERTY_TYPES} onChange={(v) => { set(i, "type", v); set(i, "default", defaultFor(v) ?? undefined); }} />
      </Row>
      {p.type === "color" && (
        <>
          <Row label="Default">
            <ColorField value={Array.isArray(p.default) ? (p.default as number[]) : [1, 1, 1, 1]} onCommit={(v) => set(i, "default", v)} />
            <ValueFields value={p.default ?? [1, 1, 1, 1]} onCommit={(v) => set(i, "default", v)} />
          </Row>
          <Row label="HDR"><input type="checkbox" checked={p.hdr ?? false} onChange={(e) => set(i, "hdr", e.target.checked)} /></Row>
        </>
      )}
      {p.type === "float" && (
        <>
          <Row label="Default"><NumberField value={typeof p.default === "number" ? p.default : 0} onCommit={(v) => set(i, "default", v)} /></Row>
          <Row label="Mode"><Select value={p.mode ?? "default"} options={["default", "slider"]} onChange={(v) => set(i, "mode", v)} /></Row>
          <Row label="Min"><NumberField value={p.min ?? 0} onCommit={(v) => set(i, "min", v)} /></Row>
          <Row label="Max"><NumberField value={p.max ?? 1} onCommit={(v) => set(i, "max", v)} /></Row>
        </>
      )}
      {p.type.startsWith("vector") && (
        <Row label="Default"><ValueFields value={p.default ?? defaultFor(p.type)} onCommit={(v) => set(i, "default", v)} /></Row>
      )}
      {p.type === "texture2d" && (
        <>
          <Row label="Default">
            <Select
              value={String(p.default ?? "white")}
              options={["white", "black", "grey", "bump", ...(project?.textures ?? []).map((t) => (path ? relativePath(path, t) : t))]}
              onChange={(v) => set(i, "default", v)}
            />
          </Row>
          <Row label="sRGB"><input type="checkbox" checked={p.srgb ?? p.default !== "bump"} onChange={(e) => set(i, "srgb", e.target.checked)} /></Row>
          <Row label="Tiling"><ValueFields value={p.tiling ?? [1, 1]} onCommit={(v) => set(i, "tiling", v)} /></Row>
          <Row label="Offset"><ValueFields value={p.offset ?? [0, 0]} onCommit={(v) => set(i, "offset", v)} /></Row>
        </>
      )}
      {p.type === "cubemap" && (
        <Row label="Default">
          {Array.isArray(p.default) ? (
            // Six faces (+X, -X, +Y, -Y, +Z, -Z): edited in the file; shown here.
            <span title={p.default.join("\n")}>six faces</span>
          ) : (
            <Select
              value={String(p.default ?? "white")}
              options={["white", "black", "grey", ...(project?.textures ?? []).map((t) => (path ? relativePath(path, t) : t))]}
              onChange={(v) => set(i, "default", v)}
            />
          )}
        </Row>
      )}
      {p.type === "sampler" && (
        <>
          <Row label="Filter"><Select value={p.filter ?? "linear"} options={["point", "linear"]} onChange={(v) => set(i, "filter", v)} /></Row>
          <Row label="Wrap"><Select value={p.wrap ?? "repeat"} options={["repeat", "clamp", "mirror"]} onChange={(v) => set(i, "wrap", v)} /></Row>
        </>
      )}
    </div>
  );
}

function SubInputs() {
  const doc = useEditor((s) => s.doc)!;
  const inputs = doc.inputs ?? [];
  return (
    <>
      <div className="section-head">
        <span>Inputs</span>
        <button className="tiny" onClick={() => edit((d) => void (d.inputs = [...(d.inputs ?? []), { name: `In${(d.inputs ?? []).length + 1}`, type: "float", default: 0 }]))}>+ add</button>
      </div>
      {inputs.map((p, i) => (
        <div className="bb-item" key={p.name + i}>
          <div className="bb-line" draggable onDragStart={(e) => e.dataTransfer.setData("application/x-penumbra-blackboard", JSON.stringify({ kind: "property", reference: p.name }))}>
            <span className="bb-name">{p.name}</span>
            <span className="muted">{p.type}</span>
            <button className="tiny" onClick={() => edit((d) => void d.inputs!.splice(i, 1))}>✕</button>
          </div>
        </div>
      ))}
    </>
  );
}

export function Inspector() {
  // The selected node and the lists its menus offer, not the whole document: an edit of
  // another node does not re-render the inspector.
  const doc = useEditor(
    useShallow((s) =>
      s.doc ? { properties: s.doc.properties, keywords: s.doc.keywords, inputs: s.doc.inputs } : null,
    ),
  );
  const node = useEditor((s) => (s.selection.length === 1 ? findNode(s.doc?.nodes, s.selection[0]) : undefined));
  const library = useEditor((s) => s.library);
  const project = useEditor((s) => s.project);
  const path = useEditor((s) => s.path);
  if (!doc) return null;
  const def = node ? library?.nodes.find((d) => d.name === node.type) : undefined;
  const setNode = (key: string, value: Json | undefined) =>
    edit((d) => {
      const n = d.nodes.find((n) => n.id === node!.id)!;
      if (value === undefined || value === "") delete n[key];
      else n[key] = value;
    });
  return (
    <div className="panel inspector">
      {node ? (
        <>
          <h3>{def?.unity_name ?? node.type}</h3>
          <div className="muted small">node {node.id}</div>
          {(def?.settings ?? []).map((s) => {
            const value = node[s.name];
            if (s.kind === "choice")
              return (
                <Row key={s.name} label={s.name}>
                  <Select value={String(value ?? s.choices[0] ?? "")} options={s.choices} onChange={(v) => setNode(s.name, v)} />
                </Row>
              );
            if (s.kind === "boolean")
              return (
                <Row key={s.name} label={s.name}>
                  <input type="checkbox" checked={value === true} onChange={(e) => setNode(s.name, e.target.checked)} />
                </Row>
              );
            if (node.type === "SubGraph" && s.name === "graph")
              return (
                <Row key={s.name} label="graph">
                  <Select
                    value={String(value ?? "")}
                    options={["", ...(project?.subgraphs ?? []).map((g) => (path ? relativePath(path, g) : g))]}
                    onChange={(v) => setNode("graph", v)}
                  />
                </Row>
              );
            if (node.type === "Property" && s.name === "property")
              return (
                <Row key={s.name} label="property">
                  <Select
                    value={String(value ?? "")}
                    options={[...(doc.properties ?? []).map((p) => p.reference), ...(doc.inputs ?? []).map((p) => p.name)]}
                    onChange={(v) => setNode("property", v)}
                  />
                </Row>
              );
            if (node.type === "Keyword" && s.name === "keyword")
              return (
                <Row key={s.name} label="keyword">
                  <Select value={String(value ?? "")} options={(doc.keywords ?? []).map((k) => k.reference)} onChange={(v) => setNode("keyword", v)} />
                </Row>
              );
            if (s.name === "body")
              return (
                <div key={s.name} className="row-block">
                  <div className="row-label">body</div>
                  <JsonText value={value ?? ""} raw onCommit={(v) => setNode("body", v)} />
                </div>
              );
            if (typeof value === "object" || s.kind === "value" || s.name.endsWith("_ports"))
              return (
                <div key={s.name} className="row-block">
                  <div className="row-label">{s.name}</div>
                  <JsonText value={value ?? null} onCommit={(v) => setNode(s.name, v === null ? undefined : v)} />
                </div>
              );
            return (
              <Row key={s.name} label={s.name}>
                <TextField value={String(value ?? "")} onCommit={(v) => setNode(s.name, v)} />
              </Row>
            );
          })}
          {node.type === "SubGraph" && typeof node.graph === "string" && path && (
            <div className="muted small">double-click the node to open {joinPath(path, node.graph)}</div>
          )}
          {def?.docs && <pre className="docs">{def.docs}</pre>}
        </>
      ) : (
        <GraphSettings />
      )}
    </div>
  );
}

function JsonText(props: { value: Json; onCommit: (v: Json) => void; raw?: boolean }) {
  const initial = props.raw ? String(props.value) : JSON.stringify(props.value, null, 1);
  const [text, setText] = useState(initial);
  const [bad, setBad] = useState(false);
  useEffect(() => setText(initial), [initial]);
  return (
    <textarea
      className={`json ${bad ? "bad" : ""}`}
      value={text}
      rows={Math.min(10, text.split("\n").length + 1)}
      onChange={(e) => setText(e.target.value)}
      onKeyDown={(e) => e.stopPropagation()}
      onBlur={() => {
        if (text === initial) return;
        if (props.raw) return props.onCommit(text);
        try {
          props.onCommit(JSON.parse(text) as Json);
          setBad(false);
        } catch {
          setBad(true);
          toast("not valid JSON", "error");
        }
      }}
    />
  );
}

function GraphSettings() {
  const doc = useEditor((s) => s.doc)!;
  const s = doc.settings ?? {};
  const set = (key: string, value: Json | undefined) =>
    edit((d) => {
      d.settings = d.settings ?? {};
      if (value === undefined) delete d.settings[key];
      else d.settings[key] = value;
    });
  return (
    <>
      <h3>Graph settings</h3>
      <Row label="name"><TextField value={doc.name ?? ""} onCommit={(v) => edit((d) => void (d.name = v))} /></Row>
      {doc.kind !== "subgraph" ? (
        <>
          <Row label="kind">
            <Select
              value={doc.kind}
              options={["lit", "unlit", "fullscreen"]}
              onChange={(v) =>
                edit((d) => {
                  const was = d.kind;
                  d.kind = v as GraphDoc["kind"];
                  if (v === "fullscreen" || was === "fullscreen") switchFullScreen(d, v === "fullscreen");
                })
              }
            />
          </Row>
          {doc.kind === "fullscreen" ? (
            <>
              <Row label="blend mode"><Select value={s.blend ?? "off"} options={["off", "alpha", "premultiply", "additive", "multiply"]} onChange={(v) => set("blend", v === "off" ? undefined : v)} /></Row>
              <Row label="depth test"><Select value={s.depth_test ?? "always"} options={["always", "less_equal", "less", "equal", "greater_equal", "greater"]} onChange={(v) => set("depth_test", v === "always" ? undefined : v)} /></Row>
              <Row label="depth write"><Select value={s.depth_write ?? "off"} options={["off", "on"]} onChange={(v) => set("depth_write", v === "off" ? undefined : v)} /></Row>
              <div className="muted small">a full-screen graph: drawn over the frame by a full_screen_pass render feature</div>
            </>
          ) : (
          <>
          <Row label="cull"><Select value={s.cull ?? "back"} options={["back", "front", "off"]} onChange={(v) => set("cull", v)} /></Row>
          <Row label="two sided"><input type="checkbox" checked={s.two_sided ?? false} onChange={(e) => set("two_sided", e.target.checked)} /></Row>
          <Row label="alpha clip"><input type="checkbox" checked={s.alpha_clip ?? false} onChange={(e) => set("alpha_clip", e.target.checked)} /></Row>
          <Row label="surface">
            <Select
              value={s.surface ?? "opaque"}
              options={["opaque", "transparent"]}
              onChange={(v) =>
                edit((d) => {
                  d.settings = d.settings ?? {};
                  // Blending settings exist only on transparent surfaces (the compiler refuses them otherwise).
                  if (v === "opaque") {
                    delete d.settings.surface;
                    delete d.settings.blend;
                    delete d.settings.preserve_specular;
                  } else d.settings.surface = "transparent";
                })
              }
            />
          </Row>
          {s.surface === "transparent" ? (
            <>
              <Row label="blending mode"><Select value={s.blend ?? "alpha"} options={["alpha", "premultiply", "additive", "multiply"]} onChange={(v) => set("blend", v)} /></Row>
              {doc.kind === "lit" && (s.blend ?? "alpha") !== "premultiply" && s.blend !== "multiply" ? (
                <Row label="preserve specular"><input type="checkbox" checked={s.preserve_specular ?? true} onChange={(e) => set("preserve_specular", e.target.checked)} /></Row>
              ) : null}
            </>
          ) : null}
          {doc.kind === "lit" ? (
            <Row label="workflow"><Select value={s.workflow ?? "simple"} options={["simple", "metallic", "specular"]} onChange={(v) => set("workflow", v === "simple" ? undefined : v)} /></Row>
          ) : null}
          {doc.kind === "lit" ? (
            <Row label="fragment normal space"><Select value={s.fragment_normal_space ?? "tangent"} options={["tangent", "object", "world"]} onChange={(v) => set("fragment_normal_space", v === "tangent" ? undefined : v)} /></Row>
          ) : null}
          <Row label="depth write"><Select value={s.depth_write ?? "auto"} options={["auto", "on", "off"]} onChange={(v) => set("depth_write", v)} /></Row>
          <Row label="depth test"><Select value={s.depth_test ?? "less_equal"} options={["less_equal", "less", "equal", "always", "greater_equal", "greater"]} onChange={(v) => set("depth_test", v)} /></Row>
          <Row label="cast shadows"><input type="checkbox" checked={s.cast_shadows ?? s.surface !== "transparent"} onChange={(e) => set("cast_shadows", e.target.checked)} /></Row>
          <Row label="receive shadows"><input type="checkbox" checked={s.receive_shadows ?? doc.kind === "lit"} onChange={(e) => set("receive_shadows", e.target.checked)} /></Row>
          </>
          )}
        </>
      ) : (
        <div className="muted small">a sub graph: its inputs are on the blackboard, its outputs on the Output node</div>
      )}
      <div className="muted small">select one node to see its settings</div>
    </>
  );
}

/** The default preview light's [azimuth, elevation] (penumbra_render::default_preview_light:
 * travelling along (-0.4, -0.6, -0.7)). */
const DEFAULT_LIGHT: [number, number] = [
  Math.round((Math.atan2(0.4, 0.7) * 180) / Math.PI),
  Math.round((Math.asin(0.6 / Math.hypot(0.4, 0.6, 0.7)) * 180) / Math.PI),
];

// One empty list: a selector must return the same value for the same state.
const NO_MODELS: string[] = [];

export function MainPreview() {
  const main = useEditor((s) => s.main);
  // Only the document's kind and keywords: not re-rendered by every edit.
  const doc = useEditor(useShallow((s) => (s.doc ? { kind: s.doc.kind, keywords: s.doc.keywords } : null)));
  const mesh = useEditor((s) => s.mainMesh);
  const model = useEditor((s) => s.mainModel);
  const view = useEditor((s) => s.mainView);
  const light = useEditor((s) => s.mainLight);
  const models = useEditor((s) => s.project?.meshes ?? NO_MODELS);
  const chosen = useEditor((s) => s.mainKeywords);
  const nodeMesh = useEditor((s) => s.nodeMesh);
  const drag = useRef<{ x: number; y: number } | null>(null);
  const viewRef = useRef<HTMLDivElement>(null);
  const hasView = !!doc && doc.kind !== "subgraph";
  useEffect(() => {
    const el = viewRef.current;
    if (!el) return;
    // A native listener: React's wheel handlers are passive, and the panel must not scroll.
    const onWheel = (e: WheelEvent) => {
      e.preventDefault();
      const v = useEditor.getState().mainView;
      const zoom = Math.max(0.1, Math.min(10, v.zoom * Math.exp(-e.deltaY * 0.0015)));
      useEditor.setState({ mainView: { ...v, zoom: Math.round(zoom * 1000) / 1000 } });
      mainPreviewNow();
    };
    el.addEventListener("wheel", onWheel, { passive: false });
    return () => el.removeEventListener("wheel", onWheel);
  }, [hasView]);
  if (!doc || doc.kind === "subgraph") return null;
  const keywords = doc.keywords ?? [];
  const enabled = chosen ?? keywords.filter((k) => k.default).map((k) => k.reference);
  const setView = (v: MainView) => {
    useEditor.setState({ mainView: v });
    mainPreviewNow();
  };
  const [az, el] = light ?? DEFAULT_LIGHT;
  const setLight = (l: [number, number] | null) => {
    useEditor.setState({ mainLight: l });
    mainPreviewNow();
  };
  const meshValue = model ? `model:${model}` : mesh;
  return (
    <div className="panel main-preview">
      <div className="section-head">
        <span>Main preview</span>
        <select
          className="main-mesh"
          value={meshValue}
          onChange={(e) => {
            const v = e.target.value;
            if (v.startsWith("model:")) useEditor.setState({ mainModel: v.slice(6) });
            else useEditor.setState({ mainMesh: v, mainModel: null });
            mainPreviewNow();
          }}
        >
          {["sphere", "cube", "quad", "plane"].map((m) => (
            <option key={m} value={m}>
              {m}
            </option>
          ))}
          {models.map((m) => (
            <option key={m} value={`model:${m}`}>
              {m.split("/").pop()}
            </option>
          ))}
        </select>
      </div>
      <div
        className="main-view"
        ref={viewRef}
        title="drag to orbit, wheel to zoom, double-click to reset"
        onPointerDown={(e) => {
          (e.currentTarget as HTMLElement).setPointerCapture?.(e.pointerId);
          drag.current = { x: e.clientX, y: e.clientY };
          e.preventDefault();
        }}
        onPointerMove={(e) => {
          const from = drag.current;
          if (!from) return;
          const dx = e.clientX - from.x;
          const dy = e.clientY - from.y;
          if (dx === 0 && dy === 0) return;
          drag.current = { x: e.clientX, y: e.clientY };
          // Grabbing the model: dragging right turns it right (the camera orbits left), and
          // dragging down shows its top (the camera orbits up).
          const v = useEditor.getState().mainView;
          const yaw = ((((v.yaw - dx * 0.5 + 180) % 360) + 360) % 360) - 180;
          const pitch = Math.max(-180, Math.min(180, v.pitch + dy * 0.5));
          setView({ ...v, yaw, pitch });
        }}
        onPointerUp={() => (drag.current = null)}
        onPointerCancel={() => (drag.current = null)}
        onDoubleClick={() => setView(DEFAULT_VIEW)}
      >
        {main?.key ? (
          <img src={previewUrl(main.key)} width={256} height={256} alt="main preview" className="main-img" draggable={false} />
        ) : (
          <div className="preview none big">{main?.error ?? "…"}</div>
        )}
      </div>
      <div className="muted small">
        yaw {Math.round(view.yaw)}° · pitch {Math.round(view.pitch)}° · zoom {view.zoom.toFixed(2)}
        {(view.yaw !== 0 || view.pitch !== 0 || view.zoom !== 1) && (
          <button className="tiny" onClick={() => setView(DEFAULT_VIEW)} title="the default view">
            reset
          </button>
        )}
      </div>
      <Row label="light azimuth">
        <input
          type="range"
          className="light-azimuth"
          min={-180}
          max={180}
          value={az}
          onChange={(e) => setLight([Number(e.target.value), el])}
        />
      </Row>
      <Row label="light elevation">
        <input
          type="range"
          className="light-elevation"
          min={-90}
          max={90}
          value={el}
          onChange={(e) => setLight([az, Number(e.target.value)])}
        />
      </Row>
      {light && (
        <button className="tiny" onClick={() => setLight(null)}>
          default light
        </button>
      )}
      {keywords.map((k) => (
        <label key={k.reference} className="row">
          <input
            type="checkbox"
            checked={enabled.includes(k.reference)}
            onChange={(e) => {
              const next = e.target.checked ? [...enabled, k.reference] : enabled.filter((x) => x !== k.reference);
              useEditor.setState({ mainKeywords: next });
              mainPreviewNow();
            }}
          />
          <span>{k.name}</span>
        </label>
      ))}
      <Row label="node previews">
        <Select value={nodeMesh ?? "auto"} options={["auto", "sphere", "cube", "quad", "plane"]} onChange={(v) => { useEditor.setState({ nodeMesh: v === "auto" ? null : v }); previewsNow(); }} />
      </Row>
    </div>
  );
}

export function Problems(props: { onSelect: (node: string) => void }) {
  const check = useEditor((s) => s.check);
  if (!check) return <div className="problems muted">checking…</div>;
  const all = [...check.errors.map((e) => ({ ...e, level: "error" })), ...check.warnings.map((w) => ({ ...w, level: "warning" }))];
  if (all.length === 0)
    return (
      <div className="problems ok">
        no errors · {check.passes.map(([p, n]) => `${p}: ${n} variant${n === 1 ? "" : "s"}`).join(", ")}
      </div>
    );
  return (
    <ul className="problems">
      {all.map((p, i) => (
        <li key={i} className={p.level} onClick={() => p.node && props.onSelect(p.node)}>
          <span className="level">{p.level}</span> {p.message}
        </li>
      ))}
    </ul>
  );
}

export function CodePanel(props: { onClose: () => void }) {
  const doc = useEditor((s) => s.doc);
  const path = useEditor((s) => s.path);
  const selection = useEditor((s) => s.selection);
  const [pass, setPass] = useState<string | null>(null);
  const [keywords, setKeywords] = useState<string[]>([]);
  const [target, setTarget] = useState("generated");
  const [result, setResult] = useState<CompileResult | null>(null);
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    if (!doc || !path) return;
    let live = true;
    api
      .compile(path, doc, pass, keywords, target === "generated" ? null : target)
      .then((r) => {
        if (!live) return;
        setResult(r);
        setError(null);
      })
      .catch((e: unknown) => live && setError(e instanceof Error ? e.message : String(e)));
    return () => {
      live = false;
    };
  }, [doc, path, pass, keywords, target]);
  const selected = selection[0];
  const text = target === "generated" ? (result?.source ?? "") : (result?.exported ?? []).map((f) => `// ---- .${f.extension}\n${f.text}`).join("\n");
  const lines = useMemo(() => text.split("\n"), [text]);
  const marks = useMemo(() => nodeLines(lines), [lines]);
  const passInfo = result?.passes.find((p) => p.name === result.pass);
  useEffect(() => {
    // Scroll the selected node's first line into view.
    document.querySelector("pre.code .hl")?.scrollIntoView({ block: "center" });
  }, [selected, text]);
  return (
    <div className="code-panel">
      <div className="section-head">
        <span>Generated code</span>
        <Select value={result?.pass ?? pass ?? ""} options={(result?.passes ?? []).map((p) => p.name)} onChange={(v) => { setPass(v); setKeywords([]); }} />
        <Select value={target} options={["generated", "wgsl", "glsl", "hlsl", "msl"]} onChange={setTarget} />
        {target !== "generated" &&
          (passInfo?.keywords ?? []).map((k) => (
            <label key={k} className="kw">
              <input type="checkbox" checked={keywords.includes(k)} onChange={(e) => setKeywords(e.target.checked ? [...keywords, k] : keywords.filter((x) => x !== k))} />
              {k}
            </label>
          ))}
        <button className="tiny" onClick={props.onClose}>✕</button>
      </div>
      {error && <div className="error small">{error}</div>}
      <pre className="code">
        {lines.map((l, i) => (
          <div key={i} className={selected && marks[i] === selected ? "hl" : ""}>
            <span className="ln">{i + 1}</span>
            {l}
          </div>
        ))}
      </pre>
    </div>
  );
}

/** For each line, the node whose `// node `id`` block it is in (the generated code's marks). */
function nodeLines(lines: string[]): (string | null)[] {
  const out: (string | null)[] = [];
  let current: string | null = null;
  for (const l of lines) {
    const t = l.trim();
    const m = /^\/\/ node `([^`]+)`/.exec(t);
    if (m) current = m[1];
    else if (t === "" || t === "}" || /^(\/\/ ----|@|fn |return|struct )/.test(t)) current = null;
    out.push(current);
  }
  return out;
}

/** Switching to or from a full-screen graph: only the settings and blocks the new kind has
 * stay (the compiler refuses the others), as Unity drops blocks a target does not have. */
function switchFullScreen(d: GraphDoc, toFullScreen: boolean): void {
  const keep = toFullScreen ? ["blend", "depth_test", "depth_write"] : [];
  if (d.settings) {
    for (const key of Object.keys(d.settings)) if (!keep.includes(key)) delete d.settings[key];
  }
  if (d.outputs && !Array.isArray(d.outputs)) {
    const outputs: Record<string, unknown> = {};
    const base = d.outputs["BaseColor"] ?? d.outputs["Color"];
    if (base !== undefined) outputs[toFullScreen || d.kind === "lit" ? "BaseColor" : "Color"] = base;
    if (d.outputs["Alpha"] !== undefined) outputs["Alpha"] = d.outputs["Alpha"];
    d.outputs = outputs as typeof d.outputs;
  }
}

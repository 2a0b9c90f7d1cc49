// The editor window: toolbar (files, breadcrumb, save), blackboard, canvas, inspector, main
// preview, problems and the code panel; the keyboard shortcuts.

import { useEffect, useState } from "react";
import { ReactFlowProvider, useReactFlow } from "@xyflow/react";
import { api } from "./api";
import { Canvas, OUTPUT_ID, removeEdges } from "./Canvas";
import { Blackboard, CodePanel, Inspector, MainPreview, Problems } from "./Panels";
import {
  deleteNodes,
  duplicateNodes,
  isDirty,
  leaveTo,
  openGraph,
  redo,
  save,
  toast,
  undo,
  useEditor,
} from "./store";
import { DocEdge, DocNode } from "./api";

interface Clipboard {
  nodes: DocNode[];
  edges: DocEdge[];
  positions: { [id: string]: [number, number] };
}
let clipboard: Clipboard | null = null;

function copySelection(): Clipboard | null {
  const s = useEditor.getState();
  if (!s.doc) return null;
  const ids = new Set(s.selection);
  const nodes = s.doc.nodes.filter((n) => ids.has(n.id));
  if (nodes.length === 0) return null;
  const edges = s.doc.edges.filter((e) => ids.has(e.from.split(".")[0]) && ids.has(e.to.split(".")[0]));
  return { nodes, edges, positions: s.doc.editor?.positions ?? {} };
}

function Shell() {
  const flow = useReactFlow();
  const path = useEditor((s) => s.path);
  const project = useEditor((s) => s.project);
  const crumbs = useEditor((s) => s.crumbs);
  const conflict = useEditor((s) => s.conflict);
  const toastMsg = useEditor((s) => s.toast);
  const dirty = useEditor((s) => isDirty(s));
  const loadError = useEditor((s) => s.loadError);
  const [code, setCode] = useState(false);

  const selectNode = (id: string) => {
    useEditor.setState({ selection: [id] });
    void flow.fitView({ nodes: [{ id }], duration: 200, maxZoom: 1 });
  };

  useEffect(() => {
    const onKey = (e: KeyboardEvent) => {
      const t = e.target as HTMLElement;
      const typing = t instanceof HTMLInputElement || t instanceof HTMLTextAreaElement || t instanceof HTMLSelectElement;
      const ctrl = e.ctrlKey || e.metaKey;
      const key = e.key.toLowerCase();
      if (ctrl && key === "s") {
        e.preventDefault();
        void save();
        return;
      }
      if (typing) return;
      if (ctrl && key === "z" && !e.shiftKey) {
        e.preventDefault();
        undo();
      } else if (ctrl && ((key === "z" && e.shiftKey) || key === "y")) {
        e.preventDefault();
        redo();
      } else if (ctrl && key === "d") {
        e.preventDefault();
        const c = copySelection();
        if (c) duplicateNodes(c.nodes, c.edges, c.positions, [40, 40]);
      } else if (ctrl && key === "c") {
        clipboard = copySelection();
      } else if (ctrl && key === "v") {
        if (clipboard) duplicateNodes(clipboard.nodes, clipboard.edges, clipboard.positions, [60, 60]);
      } else if (key === "delete" || key === "backspace") {
        const s = useEditor.getState();
        const selectedEdges = flow.getEdges().filter((x) => x.selected).map((x) => x.id);
        if (selectedEdges.length) removeEdges(selectedEdges);
        deleteNodes(s.selection.filter((id) => id !== OUTPUT_ID && !id.startsWith("__")));
        useEditor.setState({ selection: [] });
      } else if (key === "a" && !ctrl) {
        void flow.fitView({ duration: 200 });
      } else if (key === "f" && !ctrl) {
        const sel = useEditor.getState().selection;
        if (sel.length) void flow.fitView({ nodes: sel.map((id) => ({ id })), duration: 200, maxZoom: 1.2 });
      } else if (key === "p" && !ctrl) {
        // Collapse or show every preview at once.
        const s = useEditor.getState();
        const anyOpen = (s.doc?.nodes ?? []).some((n) => !s.collapsed[n.id]);
        const collapsed: { [id: string]: boolean } = {};
        for (const n of s.doc?.nodes ?? []) collapsed[n.id] = anyOpen;
        useEditor.setState({ collapsed });
      }
    };
    const onLeave = (e: BeforeUnloadEvent) => {
      if (isDirty()) {
        e.preventDefault();
        e.returnValue = "";
      }
    };
    window.addEventListener("keydown", onKey);
    window.addEventListener("beforeunload", onLeave);
    return () => {
      window.removeEventListener("keydown", onKey);
      window.removeEventListener("beforeunload", onLeave);
    };
  }, [flow]);

  const newGraph = async (kind: string) => {
    const sub = kind === "subgraph";
    const name = window.prompt(`new ${sub ? "sub graph" : "graph"}: file path in the project`, sub ? "new.subgraph.json" : "new.graph.json");
    if (!name) return;
    try {
      const loaded = await api.newGraph(name, kind);
      useEditor.setState({ project: await api.project() });
      await openGraph(loaded.path);
    } catch (e) {
      toast(e instanceof Error ? e.message : String(e), "error");
    }
  };

  const saveAs = async () => {
    const target = window.prompt("save as (path in the project)", path ?? "copy.graph.json");
    if (!target) return;
    if (await save(false, target)) useEditor.setState({ project: await api.project() });
  };

  const allGraphs = [...(project?.graphs ?? []), ...(project?.subgraphs ?? [])];
  return (
    <div className="app">
      <div className="toolbar">
        <strong>Penumbra</strong>
        <select
          className="open"
          value={path ?? ""}
          onChange={(e) => {
            if (isDirty() && !window.confirm("discard the unsaved changes?")) return;
            void openGraph(e.target.value);
          }}
        >
          {!path && <option value="">open a graph…</option>}
          {allGraphs.map((g) => (
            <option key={g} value={g}>
              {g}
            </option>
          ))}
        </select>
        <span className="crumbs">
          {crumbs.map((c, i) => (
            <span key={i}>
              <a onClick={() => (!isDirty() || window.confirm("discard the unsaved changes?")) && leaveTo(i)}>{c.path.split("/").pop()}</a> ›{" "}
            </span>
          ))}
          <span className="current">
            {path?.split("/").pop()}
            {dirty && <span className="dirty" title="unsaved changes"> ●</span>}
          </span>
        </span>
        <span className="spacer" />
        <button onClick={() => void newGraph("lit")}>New graph</button>
        <button onClick={() => void newGraph("subgraph")}>New sub graph</button>
        <button onClick={() => void save()} title="Ctrl+S">Save</button>
        <button onClick={() => void saveAs()}>Save as</button>
        <button onClick={() => undo()} title="Ctrl+Z">Undo</button>
        <button onClick={() => redo()} title="Ctrl+Shift+Z">Redo</button>
        <button onClick={() => setCode(!code)}>Code</button>
      </div>
      {conflict && (
        <div className="conflict">
          <span>{conflict.message}</span>
          <button onClick={() => path && void openGraph(path, true)}>Reload from disk</button>
          <button onClick={() => void save(true)}>Overwrite with mine</button>
          <button onClick={() => useEditor.setState({ conflict: null })}>Dismiss</button>
        </div>
      )}
      <div className="main">
        <div className="side side-left">
          <Blackboard />
        </div>
        <div className="center">
          {loadError ? <div className="canvas empty error">{loadError}</div> : <Canvas />}
          {code && <CodePanel onClose={() => setCode(false)} />}
          <Problems onSelect={selectNode} />
        </div>
        <div className="side side-right">
          <MainPreview />
          <Inspector />
        </div>
      </div>
      {toastMsg && <div className={`toast ${toastMsg.kind}`}>{toastMsg.text}</div>}
    </div>
  );
}

export function App() {
  return (
    <ReactFlowProvider>
      <Shell />
    </ReactFlowProvider>
  );
}

// The node canvas: the document's nodes, edges, master stack, groups and notes as React Flow
// elements. React Flow's state is derived from the document; every change goes back through
// the store (one undo step each).

import { memo, useCallback, useMemo, useRef, useState } from "react";
import {
  Background,
  Controls,
  Edge,
  Handle,
  MiniMap,
  Node,
  NodeChange,
  NodeProps,
  OnConnectEnd,
  Position,
  ReactFlow,
  useReactFlow,
  Connection,
  EdgeChange,
} from "@xyflow/react";
import { useShallow } from "zustand/react/shallow";
import { api, GraphDoc } from "./api";
import { GraphNode, typeColor, ValueFields } from "./GraphNode";
import {
  addNode,
  deleteNodes,
  edit,
  enterSubGraph,
  joinPath,
  outputSource,
  replaceDoc,
  setOutputSource,
  splitRef,
  toast,
  useEditor,
} from "./store";
import { NodeSearch, SearchRequest } from "./NodeSearch";

export const OUTPUT_ID = "__output";
/** The data of every graph node (GraphNode reads its node from the store). */
const NO_DATA = {};
const NODE_W = 230;
const NODE_H = 250;

function OutputNodeView() {
  const check = useEditor((s) => s.check);
  // Only what the master stack shows (its slots' sources): not re-rendered by every edit.
  const doc = useEditor(
    useShallow((s) =>
      s.doc ? { kind: s.doc.kind, outputs: s.doc.outputs, normalSpace: s.doc.settings?.fragment_normal_space, workflow: s.doc.settings?.workflow } : null,
    ),
  );
  if (!doc) return null;
  // As Unity's stack, only the normal block of the graph's Fragment Normal Space shows (one of
  // another space stays while it is connected, so its error has a place to point at).
  const normalBlock = { tangent: "NormalTS", object: "NormalOS", world: "NormalWS" }[String(doc.normalSpace ?? "tangent")] ?? "NormalTS";
  // Likewise the workflow's blocks: Metallic in the metallic workflow, Specular in the others.
  const workflowBlock = doc.workflow === "metallic" ? "Metallic" : "Specular";
  const slots = (check?.slots ?? []).filter(
    (s) =>
      outputSource(doc, s.name) !== null ||
      (["NormalTS", "NormalOS", "NormalWS"].includes(s.name)
        ? s.name === normalBlock
        : ["Metallic", "Specular"].includes(s.name)
          ? s.name === workflowBlock
          : true),
  );
  const stages = ["vertex", "fragment"];
  return (
    <div className="gnode master" data-node-id={OUTPUT_ID}>
      {stages.map((stage) => {
        const list = slots.filter((s) => s.stage === stage);
        if (list.length === 0) return null;
        return (
          <div key={stage}>
            <div className="gnode-title">{doc.kind === "subgraph" ? "Output" : stage === "vertex" ? "Vertex" : "Fragment"}</div>
            {list.map((slot) => {
              const connected = outputSource(doc, slot.name) !== null;
              return (
                <div className="port in" key={slot.name} data-port={slot.name}>
                  <Handle type="target" position={Position.Left} id={slot.name} style={{ background: typeColor(slot.type) }} />
                  <span className="port-name">{slot.name}</span>
                  {!connected && slot.value !== null && doc.kind !== "subgraph" && (
                    <ValueFields
                      value={slot.value}
                      onCommit={(v) =>
                        edit((d) => {
                          if (!Array.isArray(d.outputs)) d.outputs = { ...(d.outputs ?? {}), [slot.name]: v };
                        })
                      }
                    />
                  )}
                </div>
              );
            })}
          </div>
        );
      })}
    </div>
  );
}

function GroupView({ data }: NodeProps) {
  return (
    <div className="group-box" style={{ width: Number(data.w), height: Number(data.h) }}>
      <div className="group-title">{String(data.title)}</div>
    </div>
  );
}

function NoteView({ data }: NodeProps) {
  return <div className="note">{String(data.text)}</div>;
}

const nodeTypes = {
  graph: GraphNode,
  output: memo(OutputNodeView),
  group: memo(GroupView),
  note: memo(NoteView),
};

/** Props of React Flow that must keep their identity across renders: a new array, object or
 * function re-renders its node and edge layers (every node wrapper, the minimap). */
const PAN_BUTTONS = [1, 2];
const PRO_OPTIONS = { hideAttribution: true };
const minimapColor = (n: Node) => (n.type === "group" ? "transparent" : "#777");

/** Whether two arrays hold the same objects in the same order. */
function sameItems<T>(a: T[], b: T[]): boolean {
  return a.length === b.length && a.every((x, i) => x === b[i]);
}

/** Whether two nodes' data objects hold the same values (their values are strings and numbers). */
function sameData(a: Record<string, unknown>, b: Record<string, unknown>): boolean {
  if (a === b) return true;
  const ka = Object.keys(a);
  return ka.length === Object.keys(b).length && ka.every((k) => a[k] === b[k]);
}

function masterPosition(doc: GraphDoc): [number, number] {
  const p = doc.editor?.positions?.[OUTPUT_ID];
  if (p) return p;
  const xs = Object.values(doc.editor?.positions ?? {});
  const maxX = Math.max(0, ...xs.map((p) => p[0]));
  const minY = Math.min(0, ...xs.map((p) => p[1]));
  return [maxX + NODE_W + 80, minY];
}

export function Canvas() {
  const doc = useEditor((s) => s.doc);
  const check = useEditor((s) => s.check);
  const selection = useEditor((s) => s.selection);
  const dragging = useEditor((s) => s.dragging);
  const path = useEditor((s) => s.path);
  const flow = useReactFlow();
  const [search, setSearch] = useState<SearchRequest | null>(null);
  const wrapper = useRef<HTMLDivElement>(null);
  const nodeCache = useRef(new Map<string, Node>());
  const edgeCache = useRef(new Map<string, Edge>());
  // The arrays last given to React Flow: an edit that changes no node or edge object gives it
  // the same array, so it neither re-adopts the nodes nor rebuilds its edge lookups.
  const nodeList = useRef<Node[]>([]);
  const edgeList = useRef<Edge[]>([]);

  const nodes: Node[] = useMemo(() => {
    if (!doc) return [];
    const pos = (id: string): [number, number] => dragging[id] ?? doc.editor?.positions?.[id] ?? [0, 0];
    // Every node (graph nodes, groups, notes, the master stack) whose place, selection and data
    // are unchanged is the same object as before: React Flow keeps its internals and does not
    // re-render it (GraphNode reads the store itself). A new object without `measured` would
    // make React Flow hide the node until it is measured again, drop the edges and minimap
    // rectangles that need its size and draw them back a frame later: with the large group
    // boxes, that repainted most of the canvas twice on every edit. So a node that must be a
    // new object carries the size React Flow last measured.
    const previous = nodeCache.current;
    const next = new Map<string, Node>();
    const out: Node[] = [];
    const reuse = (node: Node) => {
      const old = previous.get(node.id);
      const same =
        old &&
        old.type === node.type &&
        old.position.x === node.position.x &&
        old.position.y === node.position.y &&
        old.selected === node.selected &&
        sameData(old.data, node.data);
      let n = node;
      if (same) n = old;
      else {
        const measured = flow.getInternalNode(node.id)?.measured;
        if (measured?.width !== undefined && measured.height !== undefined) n = { ...node, measured: { width: measured.width, height: measured.height } };
      }
      next.set(n.id, n);
      out.push(n);
    };
    for (const [i, g] of (doc.editor?.groups ?? []).entries()) {
      const ps = g.nodes.map(pos);
      if (ps.length === 0) continue;
      const x0 = Math.min(...ps.map((p) => p[0])) - 30;
      const y0 = Math.min(...ps.map((p) => p[1])) - 50;
      const x1 = Math.max(...ps.map((p) => p[0])) + NODE_W + 30;
      const y1 = Math.max(...ps.map((p) => p[1])) + NODE_H + 30;
      reuse({
        id: `__group_${i}`,
        type: "group",
        position: { x: x0, y: y0 },
        data: { title: g.title, w: x1 - x0, h: y1 - y0 },
        selectable: false,
        draggable: false,
        connectable: false,
        zIndex: -1,
      });
    }
    for (const [i, n] of (doc.editor?.notes ?? []).entries()) {
      const [x, y] = dragging[`__note_${i}`] ?? n.position;
      reuse({
        id: `__note_${i}`,
        type: "note",
        position: { x, y },
        data: { text: n.text },
        connectable: false,
      });
    }
    for (const n of doc.nodes) {
      const [x, y] = pos(n.id);
      reuse({ id: n.id, type: "graph", position: { x, y }, data: NO_DATA, selected: selection.includes(n.id) });
    }
    const [mx, my] = dragging[OUTPUT_ID] ?? masterPosition(doc);
    reuse({ id: OUTPUT_ID, type: "output", position: { x: mx, y: my }, data: NO_DATA, deletable: false, selected: selection.includes(OUTPUT_ID) });
    nodeCache.current = next;
    nodeList.current = sameItems(nodeList.current, out) ? nodeList.current : out;
    return nodeList.current;
  }, [doc, selection, dragging, flow]);

  const edges: Edge[] = useMemo(() => {
    if (!doc) return [];
    const typeOf = (ref: string) => {
      const [n, p] = splitRef(ref);
      return check?.nodes[n]?.outputs.find((o) => o.name === p)?.type ?? "float";
    };
    // As with nodes: an edge whose ends and colour are unchanged is the same object as before.
    const previous = edgeCache.current;
    const next = new Map<string, Edge>();
    const reuse = (edge: Edge): Edge => {
      const old = previous.get(edge.id);
      const same = old && old.style?.stroke === edge.style?.stroke;
      const e = same ? old : edge;
      next.set(e.id, e);
      return e;
    };
    const out: Edge[] = doc.edges.map((e) => {
      const [a, ap] = splitRef(e.from);
      const [b, bp] = splitRef(e.to);
      return reuse({
        id: `${e.from}->${e.to}`,
        source: a,
        sourceHandle: ap,
        target: b,
        targetHandle: bp,
        style: { stroke: typeColor(typeOf(e.from)), strokeWidth: 2 },
      });
    });
    const slots = Array.isArray(doc.outputs)
      ? doc.outputs.map((o) => [o.name, o.from] as const)
      : Object.entries(doc.outputs ?? {}).map(([k, v]) => [k, typeof v === "string" ? v : undefined] as const);
    for (const [slot, from] of slots) {
      if (!from) continue;
      const [a, ap] = splitRef(from);
      out.push(
        reuse({
          id: `${from}->${OUTPUT_ID}.${slot}`,
          source: a,
          sourceHandle: ap,
          target: OUTPUT_ID,
          targetHandle: slot,
          style: { stroke: typeColor(typeOf(from)), strokeWidth: 2 },
        }),
      );
    }
    edgeCache.current = next;
    edgeList.current = sameItems(edgeList.current, out) ? edgeList.current : out;
    return edgeList.current;
  }, [doc, check]);

  const onNodesChange = useCallback((changes: NodeChange[]) => {
    const s = useEditor.getState();
    let selection = s.selection;
    let dragging = s.dragging;
    const finished: [string, [number, number]][] = [];
    for (const c of changes) {
      if (c.type === "select") {
        selection = c.selected ? [...selection.filter((x) => x !== c.id), c.id] : selection.filter((x) => x !== c.id);
      } else if (c.type === "position" && c.position) {
        const p: [number, number] = [Math.round(c.position.x), Math.round(c.position.y)];
        if (c.dragging) dragging = { ...dragging, [c.id]: p };
        else finished.push([c.id, p]);
      } else if (c.type === "position" && c.dragging === false && dragging[c.id]) {
        finished.push([c.id, dragging[c.id]]);
      }
    }
    if (selection !== s.selection) useEditor.setState({ selection });
    if (dragging !== s.dragging) useEditor.setState({ dragging });
    if (finished.length) {
      const rest = { ...useEditor.getState().dragging };
      for (const [id] of finished) delete rest[id];
      edit((d) => {
        for (const [id, p] of finished) {
          const note = /^__note_(\d+)$/.exec(id);
          if (note) d.editor!.notes![Number(note[1])].position = p;
          else d.editor!.positions![id] = p;
        }
      });
      useEditor.setState({ dragging: rest });
    }
  }, []);

  const onNodeDragStop = useCallback(() => {
    const s = useEditor.getState();
    const entries = Object.entries(s.dragging);
    if (entries.length === 0) return;
    edit((d) => {
      for (const [id, p] of entries) {
        const note = /^__note_(\d+)$/.exec(id);
        if (note) d.editor!.notes![Number(note[1])].position = p;
        else d.editor!.positions![id] = p;
      }
    });
    useEditor.setState({ dragging: {} });
  }, []);

  const onEdgesChange = useCallback((changes: EdgeChange[]) => {
    const removed = changes.filter((c) => c.type === "remove").map((c) => c.id);
    if (removed.length) removeEdges(removed);
  }, []);

  const connect = useCallback(
    async (from: string, to: string): Promise<boolean> => {
      const s = useEditor.getState();
      if (!s.doc || !s.path) return false;
      const [toNode, toPort] = splitRef(to);
      if (toNode === OUTPUT_ID) {
        setOutputSource(toPort, from);
        return true;
      }
      try {
        const r = await api.connect(s.path, s.doc, from, to);
        if (r.ok && r.doc) {
          replaceDoc(r.doc);
          return true;
        }
        toast(`connection refused: ${r.reason}`, "error");
      } catch (e) {
        toast(e instanceof Error ? e.message : String(e), "error");
      }
      return false;
    },
    [],
  );

  const onConnect = useCallback(
    (c: Connection) => {
      if (!c.source || !c.target || !c.sourceHandle || !c.targetHandle) return;
      void connect(`${c.source}.${c.sourceHandle}`, `${c.target}.${c.targetHandle}`);
    },
    [connect],
  );

  const onConnectEnd: OnConnectEnd = useCallback(
    (event, state) => {
      if (state.isValid || !state.fromNode || !state.fromHandle) return;
      const point = "changedTouches" in event ? event.changedTouches[0] : event;
      const at = flow.screenToFlowPosition({ x: point.clientX, y: point.clientY });
      setSearch({
        screen: [point.clientX, point.clientY],
        flow: [at.x, at.y],
        from: { node: state.fromNode.id, port: state.fromHandle.id ?? "", output: state.fromHandle.type === "source" },
      });
    },
    [flow],
  );

  const openSearchAt = useCallback(
    (x: number, y: number) => {
      const at = flow.screenToFlowPosition({ x, y });
      setSearch({ screen: [x, y], flow: [at.x, at.y], from: null });
    },
    [flow],
  );

  const onPaneContextMenu = useCallback(
    (e: MouseEvent | React.MouseEvent) => {
      e.preventDefault();
      openSearchAt(e.clientX, e.clientY);
    },
    [openSearchAt],
  );

  const onNodeDoubleClick = useCallback((_: React.MouseEvent, n: Node) => {
    const s = useEditor.getState();
    const node = s.doc?.nodes.find((x) => x.id === n.id);
    if (node?.type === "SubGraph" && typeof node.graph === "string" && s.path) void enterSubGraph(joinPath(s.path, node.graph));
  }, []);

  const onDrop = (e: React.DragEvent) => {
    const data = e.dataTransfer.getData("application/x-penumbra-blackboard");
    if (!data) return;
    e.preventDefault();
    const item = JSON.parse(data) as { kind: "property" | "keyword"; reference: string };
    const at = flow.screenToFlowPosition({ x: e.clientX, y: e.clientY });
    if (item.kind === "property") addNode({ type: "Property", property: item.reference }, [at.x, at.y]);
    else addNode({ type: "Keyword", keyword: item.reference }, [at.x, at.y]);
  };

  if (!doc) return <div className="canvas empty">{path ? "loading…" : "open a graph"}</div>;
  return (
    <div
      className="canvas"
      ref={wrapper}
      onDragOver={(e) => e.preventDefault()}
      onDrop={onDrop}
      tabIndex={0}
      onKeyDown={(e) => {
        if (e.key === " " && !(e.target instanceof HTMLInputElement) && !(e.target instanceof HTMLTextAreaElement)) {
          e.preventDefault();
          const r = wrapper.current!.getBoundingClientRect();
          openSearchAt(r.left + r.width / 2, r.top + r.height / 3);
        }
      }}
    >
      <ReactFlow
        nodes={nodes}
        edges={edges}
        nodeTypes={nodeTypes}
        onNodesChange={onNodesChange}
        onNodeDragStop={onNodeDragStop}
        onNodeDoubleClick={onNodeDoubleClick}
        zoomOnDoubleClick={false}
        onEdgesChange={onEdgesChange}
        onConnect={onConnect}
        onConnectEnd={onConnectEnd}
        onPaneContextMenu={onPaneContextMenu}
        deleteKeyCode={null}
        selectionOnDrag
        panOnDrag={PAN_BUTTONS}
        selectionKeyCode={null}
        multiSelectionKeyCode="Shift"
        minZoom={0.05}
        maxZoom={2}
        fitView
        colorMode="dark"
        proOptions={PRO_OPTIONS}
      >
        <Background />
        <Controls showInteractive={false} />
        <MiniMap pannable zoomable maskColor="rgba(20, 20, 20, 0.6)" nodeColor={minimapColor} />
      </ReactFlow>
      {search && (
        <NodeSearch
          request={search}
          onClose={() => setSearch(null)}
          onConnect={connect}
        />
      )}
    </div>
  );
}

/** Removes edges by React Flow id (`from->to`). */
export function removeEdges(ids: string[]): void {
  const gone = new Set(ids);
  const outputs: string[] = [];
  for (const id of ids) {
    const to = id.split("->")[1] ?? "";
    if (to.startsWith(OUTPUT_ID + ".")) outputs.push(to.slice(OUTPUT_ID.length + 1));
  }
  edit((d) => {
    d.edges = d.edges.filter((e) => !gone.has(`${e.from}->${e.to}`));
    for (const slot of outputs) {
      if (Array.isArray(d.outputs)) {
        const o = d.outputs.find((o) => o.name === slot);
        if (o) delete o.from;
      } else if (d.outputs) delete d.outputs[slot];
    }
  });
}

export { deleteNodes };

// The server's API, typed. These types mirror the Rust types of crates/editor/src/api.rs and
// metadata.rs field for field; crates/editor/tests/api.rs checks the server's JSON has exactly
// these keys (see SCHEMA_KEYS below, which that test reads).

export type Json = null | boolean | number | string | Json[] | { [key: string]: Json };

/** A graph document as written in .graph.json (docs/graph-format.md). */
export interface GraphDoc {
  format: number;
  kind: "lit" | "unlit" | "fullscreen" | "subgraph";
  name?: string;
  settings?: GraphSettings;
  properties?: Property[];
  keywords?: Keyword[];
  inputs?: SubInput[];
  nodes: DocNode[];
  edges: DocEdge[];
  outputs?: { [slot: string]: Json } | SubOutput[];
  editor?: EditorLayout;
}

export interface GraphSettings {
  cull?: "back" | "front" | "off";
  two_sided?: boolean;
  alpha_clip?: boolean;
  cast_shadows?: boolean;
  receive_shadows?: boolean;
  surface?: "opaque" | "transparent";
  /** A transparent surface's Blending Mode; a full-screen graph's Blend Mode (also `off`). */
  blend?: "off" | "alpha" | "premultiply" | "additive" | "multiply";
  preserve_specular?: boolean;
  depth_write?: "auto" | "on" | "off";
  fragment_normal_space?: "tangent" | "object" | "world";
  /** The Lit stack's lighting: Blinn-Phong (default) or URP's PBR Lit. */
  workflow?: "simple" | "metallic" | "specular";
  depth_test?: "less_equal" | "less" | "equal" | "always" | "greater_equal" | "greater";
  [key: string]: Json | undefined;
}

export interface Property {
  name: string;
  reference: string;
  type: string;
  default?: Json;
  hdr?: boolean;
  mode?: string;
  min?: number;
  max?: number;
  srgb?: boolean;
  tiling?: number[];
  offset?: number[];
  filter?: string;
  wrap?: string;
  [key: string]: Json | undefined;
}

export interface Keyword {
  name: string;
  reference: string;
  type: string;
  definition?: string;
  default?: boolean;
  scope?: string;
  stage?: string;
  [key: string]: Json | undefined;
}

export interface SubInput {
  name: string;
  type: string;
  default?: Json;
  [key: string]: Json | undefined;
}

export interface SubOutput {
  name: string;
  type: string;
  from?: string;
  value?: Json;
  [key: string]: Json | undefined;
}

export interface DocNode {
  id: string;
  type: string;
  inputs?: { [port: string]: Json };
  [setting: string]: Json | undefined;
}

export interface DocEdge {
  from: string;
  to: string;
  [key: string]: Json | undefined;
}

export interface Group {
  title: string;
  nodes: string[];
  [key: string]: Json | undefined;
}

export interface Note {
  text: string;
  position: [number, number];
  [key: string]: Json | undefined;
}

export interface EditorLayout {
  positions?: { [id: string]: [number, number] };
  groups?: Group[];
  notes?: Note[];
}

// ---- responses ---------------------------------------------------------------------------------

export interface ProjectInfo {
  root: string;
  open: string | null;
  adapter: string | null;
  graphs: string[];
  subgraphs: string[];
  textures: string[];
  scenes: string[];
  meshes: string[];
}

export interface Loaded {
  path: string;
  text: string;
  doc: GraphDoc;
  version: string;
}

export interface PortInfo {
  name: string;
  type: string;
  default: Json | null;
  binding: string | null;
  required: boolean;
}

export interface SettingInfo {
  name: string;
  kind: "choice" | "boolean" | "string" | "value";
  choices: string[];
}

export interface NodeType {
  name: string;
  unity_name: string;
  category: string;
  inputs: PortInfo[];
  outputs: PortInfo[];
  settings: SettingInfo[];
  special: boolean;
  docs: string;
}

export interface TypeInfo {
  name: string;
  color: string;
}

export interface NodeLibrary {
  nodes: NodeType[];
  types: TypeInfo[];
}

export interface Problem {
  kind: string;
  node: string | null;
  port: string | null;
  file: string;
  location: [number, number] | null;
  message: string;
}

export interface ResolvedPort {
  name: string;
  type: string;
  connected: boolean;
  value: Json | null;
  binding: string | null;
}

export interface NodePorts {
  inputs: ResolvedPort[];
  outputs: ResolvedPort[];
}

export interface SlotInfo {
  name: string;
  type: string;
  stage: string;
  connected: boolean;
  value: Json | null;
}

export interface CheckResult {
  errors: Problem[];
  warnings: Problem[];
  nodes: { [id: string]: NodePorts };
  passes: [string, number][];
  slots: SlotInfo[];
}

export interface ConnectResult {
  ok: boolean;
  reason: string | null;
  doc: GraphDoc | null;
}

export interface PassInfo {
  name: string;
  keywords: string[];
}

export interface ExportedText {
  extension: string;
  text: string;
}

export interface CompileResult {
  passes: PassInfo[];
  pass: string;
  source: string;
  exported: ExportedText[];
}

export interface PreviewSlot {
  key: string | null;
  error: string | null;
  compile_ms: number;
}

/** The main preview's view (`main_view` of POST /api/previews; ViewRequest in api.rs). */
export interface ViewRequest {
  yaw: number;
  pitch: number;
  zoom: number;
  /** The direction the light travels, world space; absent for the default light. */
  light?: [number, number, number];
}

export interface PreviewsResult {
  nodes: { [id: string]: PreviewSlot };
  main: PreviewSlot | null;
}

export interface Saved {
  path: string;
  version: string;
  text: string;
}

export type ServerEvent =
  | { type: "preview_ready"; key: string; draw_ms: number }
  | { type: "preview_failed"; key: string; message: string }
  | { type: "file_changed"; path: string; version: string | null };

/** The keys of each response type, checked against the server's JSON by the Rust API test. */
export const SCHEMA_KEYS = {
  ProjectInfo: ["root", "open", "adapter", "graphs", "subgraphs", "textures", "scenes", "meshes"],
  Loaded: ["path", "text", "doc", "version"],
  NodeType: ["name", "unity_name", "category", "inputs", "outputs", "settings", "special", "docs"],
  PortInfo: ["name", "type", "default", "binding", "required"],
  CheckResult: ["errors", "warnings", "nodes", "passes", "slots"],
  Problem: ["kind", "node", "port", "file", "location", "message"],
  ResolvedPort: ["name", "type", "connected", "value", "binding"],
  SlotInfo: ["name", "type", "stage", "connected", "value"],
  ConnectResult: ["ok", "reason", "doc"],
  CompileResult: ["passes", "pass", "source", "exported"],
  PreviewsResult: ["nodes", "main"],
  PreviewSlot: ["key", "error", "compile_ms"],
  Saved: ["path", "version", "text"],
} as const;

// ---- calls -------------------------------------------------------------------------------------

/** An error the server answered with (`{"error": ...}`), with its status and body. */
export class ApiError extends Error {
  constructor(
    message: string,
    public status: number,
    public body: { [key: string]: Json },
  ) {
    super(message);
  }
}

async function call<T>(method: "GET" | "POST", url: string, body?: unknown): Promise<T> {
  const response = await fetch(url, {
    method,
    headers: body === undefined ? {} : { "content-type": "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
    credentials: "same-origin",
  });
  const json = (await response.json().catch(() => ({ error: response.statusText }))) as {
    [key: string]: Json;
  };
  if (!response.ok) {
    throw new ApiError(String(json.error ?? response.statusText), response.status, json);
  }
  return json as T;
}

export const api = {
  project: () => call<ProjectInfo>("GET", "/api/project"),
  load: (path: string) => call<Loaded>("GET", `/api/graph?path=${encodeURIComponent(path)}`),
  nodes: () => call<NodeLibrary>("GET", "/api/nodes"),
  check: (path: string, doc: GraphDoc, validate = true) =>
    call<CheckResult>("POST", "/api/check", { path, doc, validate }),
  connect: (path: string, doc: GraphDoc, from: string, to: string) =>
    call<ConnectResult>("POST", "/api/connect", { path, doc, from, to }),
  compatible: (path: string, doc: GraphDoc, from: string | null, to: string | null) =>
    call<{ type: string; port: string }[]>("POST", "/api/compatible", { path, doc, from, to }),
  compile: (path: string, doc: GraphDoc, pass: string | null, keywords: string[], target: string | null) =>
    call<CompileResult>("POST", "/api/compile", { path, doc, pass, keywords, target }),
  previews: (
    path: string,
    doc: GraphDoc,
    options: {
      mesh?: string | null;
      main_mesh?: string;
      main_model?: string;
      main_view?: ViewRequest;
      size?: number;
      nodes?: string[];
      keywords?: string[];
      priority?: string[];
    },
  ) => call<PreviewsResult>("POST", "/api/previews", { path, doc, ...options }),
  save: (path: string, doc: GraphDoc, base_version: string | null, force = false) =>
    call<Saved>("POST", "/api/save", { path, doc, base_version, force }),
  newGraph: (path: string, kind: string) => call<Loaded>("POST", "/api/new", { path, kind }),
};

export function previewUrl(key: string): string {
  return `/api/preview/${key}`;
}

import { StrictMode } from "react";
import { createRoot } from "react-dom/client";
import "@xyflow/react/dist/style.css";
import "./styles.css";
import { App } from "./App";
import { api } from "./api";
import { openGraph, toast, useEditor } from "./store";
import { startSync, timings } from "./sync";

async function boot(): Promise<void> {
  startSync();
  try {
    const [library, project] = await Promise.all([api.nodes(), api.project()]);
    useEditor.setState({ library, project });
    const wanted = new URL(window.location.href).searchParams.get("graph");
    const first = wanted ?? project.open ?? project.graphs[0] ?? project.subgraphs[0];
    if (first) await openGraph(first);
  } catch (e) {
    toast(e instanceof Error ? e.message : String(e), "error");
  }
}

// For the browser tests and the benchmark: the store and the preview timings.
(window as unknown as { penumbra: unknown }).penumbra = { useEditor, timings };

createRoot(document.getElementById("root")!).render(
  <StrictMode>
    <App />
  </StrictMode>,
);
void boot();

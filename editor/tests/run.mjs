// The editor in a real browser (Debian's chromium, headless, through playwright-core): open the
// cel graph, count nodes and edges, add a node through the search, wire it, change a constant
// and see the preview change, undo, refuse an invalid connection, save and check the file with
// `penumbra graph check`, compare a preview with `penumbra graph preview --node`, and no
// console errors. Saves the screenshot docs/editor.png.

import assert from "node:assert/strict";
import { readFileSync, writeFileSync, mkdirSync } from "node:fs";
import path from "node:path";
import { celProject, cli, launchBrowser, penumbraBinary, repo, startEditor, waitForPreviews } from "./harness.mjs";

const bin = penumbraBinary();
const dir = celProject();
const graphFile = path.join(dir, "cel/cel.graph.json");
const { child, url } = await startEditor(dir, bin);
const browser = await launchBrowser();
const consoleErrors = [];
let step = "start";
const log = (s) => {
  step = s;
  console.log(`  ${s}`);
};

try {
  const page = await browser.newPage({ viewport: { width: 1600, height: 1000 } });
  page.on("console", (m) => m.type() === "error" && consoleErrors.push(m.text()));
  page.on("pageerror", (e) => consoleErrors.push(String(e)));

  log("open the cel graph");
  await page.goto(url);
  const doc = JSON.parse(readFileSync(graphFile, "utf8"));
  await page.waitForSelector(".react-flow__node-graph");
  const nodeCount = await page.locator(".react-flow__node-graph").count();
  assert.equal(nodeCount, doc.nodes.length, "nodes on the canvas");
  const outputEdges = Object.values(doc.outputs).filter((v) => typeof v === "string").length;
  await page.waitForFunction((n) => document.querySelectorAll(".react-flow__edge").length === n, doc.edges.length + outputEdges);
  assert.equal(await page.locator(".react-flow__node-group").count(), doc.editor.groups.length, "groups");
  await waitForPreviews(page);
  await page.waitForSelector(".problems.ok");

  log("screenshot");
  await page.keyboard.press("a");
  await page.waitForTimeout(400);
  await waitForPreviews(page);
  mkdirSync(path.join(repo, "docs"), { recursive: true });
  await page.screenshot({ path: path.join(repo, "docs/editor.png") });
  // A closer look: the diffuse and specular parts.
  await page.evaluate(() => window.penumbra.useEditor.setState({ selection: ["n_dot_l", "diffuse_ramp", "half_sum", "specular_ramp"] }));
  await page.locator(".canvas").focus();
  await page.keyboard.press("f");
  await page.waitForTimeout(400);
  await page.evaluate(() => window.penumbra.useEditor.setState({ selection: [] }));
  await waitForPreviews(page);
  await page.screenshot({ path: path.join(repo, "docs/editor-detail.png") });

  const store = (expr) => page.evaluate(expr);
  const previewKey = (id) =>
    page.locator(`.react-flow__node[data-id="${id}"] img.preview`).getAttribute("data-key");
  const imageBytes = (id) =>
    page.evaluate(async (id) => {
      const img = document.querySelector(`.react-flow__node[data-id="${id}"] img.preview`);
      const r = await fetch(img.src);
      return [...new Uint8Array(await r.arrayBuffer())];
    }, id);
  const frame = async (ids) => {
    await page.evaluate((ids) => window.penumbra.useEditor.setState({ selection: ids }), ids);
    await page.locator(".canvas").focus();
    await page.keyboard.press("f");
    await page.waitForTimeout(400);
  };
  const handle = (node, port, type) =>
    page.locator(`.react-flow__node[data-id="${node}"] .react-flow__handle-${type === "source" ? "right" : "left"}[data-handleid="${port}"]`);
  const drag = async (from, to) => {
    const a = await from.boundingBox();
    const b = await to.boundingBox();
    await page.mouse.move(a.x + a.width / 2, a.y + a.height / 2);
    await page.mouse.down();
    await page.mouse.move((a.x + b.x) / 2, (a.y + b.y) / 2, { steps: 5 });
    await page.mouse.move(b.x + b.width / 2, b.y + b.height / 2, { steps: 5 });
    await page.mouse.up();
  };

  log("add a node through the search");
  await frame(["gloss", "smoothness"]);
  await page.locator(".canvas").focus();
  await page.keyboard.press(" ");
  await page.locator(".search-input").fill("float");
  await page.keyboard.press("Enter");
  await page.waitForSelector('.react-flow__node[data-id="float"]');
  assert.equal(await store(() => window.penumbra.useEditor.getState().doc.nodes.length), doc.nodes.length + 1);

  log("wire it into gloss.B");
  await frame(["float", "gloss"]);
  const glossBefore = await previewKey("gloss");
  await drag(handle("float", "Out", "source"), handle("gloss", "B", "target"));
  await page.waitForFunction(() =>
    window.penumbra.useEditor.getState().doc.edges.some((e) => e.from === "float.Out" && e.to === "gloss.B"),
  );

  log("change a constant: the preview changes");
  await waitForPreviews(page);
  const floatBefore = await previewKey("float");
  const floatBytesBefore = await imageBytes("float");
  const field = page.locator('.react-flow__node[data-id="float"] [data-port="X"] input');
  await field.fill("0.75");
  await field.press("Enter");
  await page.waitForFunction(
    (k) => document.querySelector('.react-flow__node[data-id="float"] img.preview')?.dataset.key !== k,
    floatBefore,
  );
  await waitForPreviews(page);
  const floatAfter = await previewKey("float");
  assert.notEqual(floatAfter, floatBefore);
  assert.notDeepEqual(await imageBytes("float"), floatBytesBefore, "the image itself changed");
  assert.notEqual(await previewKey("gloss"), glossBefore, "the node it feeds changed too");

  log("undo restores the image");
  await page.locator(".canvas").focus();
  await page.keyboard.press("Control+z");
  await page.waitForFunction(
    (k) => document.querySelector('.react-flow__node[data-id="float"] img.preview')?.dataset.key === k,
    floatBefore,
  );
  await waitForPreviews(page);
  assert.deepEqual(await imageBytes("float"), floatBytesBefore);
  await page.keyboard.press("Control+Shift+z");
  await page.waitForFunction(
    (k) => document.querySelector('.react-flow__node[data-id="float"] img.preview')?.dataset.key === k,
    floatAfter,
  );

  log("an invalid connection is refused with its reason");
  await frame(["ramp", "exponent"]);
  const edgesBefore = await store(() => window.penumbra.useEditor.getState().doc.edges.length);
  await drag(handle("ramp", "Out", "source"), handle("exponent", "B", "target"));
  const toast = page.locator(".toast.error");
  await toast.waitFor();
  const reason = await toast.textContent();
  assert.match(reason, /connection refused: .*exponent/, reason);
  assert.equal(await store(() => window.penumbra.useEditor.getState().doc.edges.length), edgesBefore);

  log("a wire dropped on empty canvas opens the search for compatible nodes and connects");
  await frame(["float"]);
  const floatOut = await handle("float", "Out", "source").boundingBox();
  await page.mouse.move(floatOut.x + floatOut.width / 2, floatOut.y + floatOut.height / 2);
  await page.mouse.down();
  await page.mouse.move(floatOut.x + 150, floatOut.y + 200, { steps: 5 });
  await page.mouse.move(floatOut.x + 300, floatOut.y + 260, { steps: 5 });
  await page.mouse.up();
  await page.locator(".search-input").waitFor();
  await page.waitForFunction(() => document.querySelectorAll(".search-list li").length > 5);
  // Screen Position has no inputs: it is not offered for a wire from an output.
  await page.locator(".search-input").fill("screen position");
  assert.equal(await page.locator(".search-list li").first().textContent(), "no node matches");
  await page.locator(".search-input").fill("multiply");
  await page.keyboard.press("Enter");
  await page.waitForFunction(() =>
    window.penumbra.useEditor.getState().doc.edges.some((e) => e.from === "float.Out" && e.to === "multiply.A"),
  );

  log("save; the file passes `penumbra graph check`");
  await page.locator(".canvas").focus();
  await page.keyboard.press("Control+s");
  await page.waitForFunction(() => !document.querySelector(".dirty"));
  const saved = JSON.parse(readFileSync(graphFile, "utf8"));
  assert.ok(saved.edges.some((e) => e.from === "float.Out" && e.to === "gloss.B"));
  assert.equal(saved.nodes.find((n) => n.id === "float").inputs.X, 0.75);
  const checkOut = cli(bin, ["graph", "check", graphFile]);
  assert.match(checkOut, /: ok/);

  log("a graph changed on disk by another program reloads in the page");
  const elsewhere = JSON.parse(readFileSync(graphFile, "utf8"));
  elsewhere.nodes.find((n) => n.id === "float").inputs.X = 0.5;
  writeFileSync(graphFile, JSON.stringify(elsewhere, null, 2));
  await page.waitForFunction(
    () => window.penumbra.useEditor.getState().doc.nodes.find((n) => n.id === "float").inputs.X === 0.5,
  );

  log("blackboard: renaming a reference renames it in its nodes; undo");
  const item = page.locator('.bb-item[data-reference="_Smoothness"]');
  await item.locator("button.tiny").first().click();
  const reference = item.locator(".bb-fields input.text").nth(1);
  await reference.fill("_Gloss");
  await reference.press("Enter");
  await page.waitForFunction(() => {
    const d = window.penumbra.useEditor.getState().doc;
    return d.nodes.find((n) => n.id === "smoothness").property === "_Gloss" && d.properties.some((p) => p.reference === "_Gloss");
  });
  await page.waitForSelector(".problems.ok");
  await page.locator(".canvas").focus();
  await page.keyboard.press("Control+z");
  await page.waitForFunction(() => window.penumbra.useEditor.getState().doc.nodes.find((n) => n.id === "smoothness").property === "_Smoothness");
  await page.keyboard.press("Control+y");

  log("a save over a file changed on disk is refused; overwrite on purpose");
  await page.waitForSelector(".dirty");
  const other = JSON.parse(readFileSync(graphFile, "utf8"));
  other.name = "Cel (edited elsewhere)";
  writeFileSync(graphFile, JSON.stringify(other, null, 2));
  await page.locator(".conflict").waitFor();
  assert.match(await page.locator(".conflict").textContent(), /changed on disk/);
  await page.locator(".canvas").focus();
  await page.keyboard.press("Control+s");
  await page.waitForFunction(() => /reload/.test(document.querySelector(".conflict")?.textContent ?? ""));
  assert.match(readFileSync(graphFile, "utf8"), /edited elsewhere/, "nothing was overwritten");
  await page.getByText("Overwrite with mine").click();
  await page.waitForFunction(() => !document.querySelector(".dirty") && !document.querySelector(".conflict"));
  const overwritten = JSON.parse(readFileSync(graphFile, "utf8"));
  assert.equal(overwritten.name, "Cel");
  assert.ok(overwritten.properties.some((p) => p.reference === "_Gloss"));
  assert.match(cli(bin, ["graph", "check", graphFile]), /: ok/);

  log("inspector: a node's setting; duplicate and delete");
  await page.evaluate(() => window.penumbra.useEditor.setState({ selection: ["normal_to_world"] }));
  const conversion = page.locator(".inspector .row", { hasText: "conversion" }).locator("select");
  await conversion.selectOption("position");
  await page.waitForFunction(() => window.penumbra.useEditor.getState().doc.nodes.find((n) => n.id === "normal_to_world").conversion === "position");
  await page.locator(".canvas").focus();
  await page.keyboard.press("Control+z");
  await page.waitForFunction(() => window.penumbra.useEditor.getState().doc.nodes.find((n) => n.id === "normal_to_world").conversion === "direction");
  await page.evaluate(() => window.penumbra.useEditor.setState({ selection: ["float"] }));
  await page.keyboard.press("Control+d");
  await page.waitForSelector('.react-flow__node[data-id="float_1"]');
  await page.keyboard.press("Delete");
  await page.waitForFunction(() => !window.penumbra.useEditor.getState().doc.nodes.some((n) => n.id === "float_1"));

  log("main preview: the keyword toggle changes the image");
  const mainKey = async () => (await page.locator("img.main-img").getAttribute("src"));
  // Let the previews of the last edit arrive first.
  await page.waitForTimeout(1500);
  await waitForPreviews(page);
  const mainBefore = await mainKey();
  await page.locator(".main-preview label", { hasText: "Use Fresnel" }).locator("input").uncheck();
  await page.waitForFunction((k) => document.querySelector("img.main-img")?.getAttribute("src") !== k, mainBefore);
  await page.locator(".main-preview label", { hasText: "Use Fresnel" }).locator("input").check();
  await page.waitForFunction((k) => document.querySelector("img.main-img")?.getAttribute("src") === k, mainBefore);

  log("code panel: the selected node's lines are highlighted; GLSL export");
  await page.evaluate(() => window.penumbra.useEditor.setState({ selection: ["rim"] }));
  await page.getByRole("button", { name: "Code" }).click();
  await page.waitForSelector("pre.code .hl");
  const highlighted = await page.locator("pre.code .hl").allTextContents();
  assert.match(highlighted[0], /node `rim` \(FresnelEffect\)/);
  assert.ok(highlighted.some((l) => /let rim_Out = /.test(l)), highlighted.join("\n"));
  await page.locator(".code-panel select").nth(1).selectOption("glsl");
  await page.waitForFunction(() => /#version 450/.test(document.querySelector("pre.code")?.textContent ?? ""));
  await page.getByRole("button", { name: "Code" }).click();

  log("double-clicking a SubGraph node opens the sub graph; the breadcrumb leads back");
  await frame(["main_light"]);
  await page.locator('.react-flow__node[data-id="main_light"] .gnode-title').dblclick();
  await page.waitForFunction(() => window.penumbra.useEditor.getState().path === "main_lighting.subgraph.json");
  await page.waitForFunction(() => document.querySelectorAll(".react-flow__node-graph").length === 2);
  await waitForPreviews(page);
  await page.locator(".crumbs a").first().click();
  await page.waitForFunction(() => window.penumbra.useEditor.getState().path === "cel.graph.json");

  log("a preview is byte-identical to `penumbra graph preview --node`");
  await frame(["n_dot_l"]);
  await waitForPreviews(page);
  const out = path.join(dir, "n_dot_l.png");
  cli(bin, ["graph", "preview", graphFile, "--node", "n_dot_l", "--size", "128", "--out", out]);
  assert.deepEqual(await imageBytes("n_dot_l"), [...readFileSync(out)]);

  log("no console errors");
  // The one refused save above is answered 409, which chromium logs as a failed resource.
  const expected = (m) => /status of 409 \(Conflict\)/.test(m);
  assert.equal(consoleErrors.filter(expected).length, 1, "the refused save");
  assert.deepEqual(consoleErrors.filter((m) => !expected(m)), []);
  console.log("browser tests: ok");
} catch (e) {
  console.error(`browser test failed at step "${step}"`);
  console.error(e);
  if (consoleErrors.length) console.error("console errors:", consoleErrors);
  process.exitCode = 1;
} finally {
  await browser.close();
  child.kill("SIGINT");
}

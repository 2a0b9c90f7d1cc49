// The editor in a real browser (Debian's chromium, headless, through playwright-core): open the
// cel graph, count nodes and edges, add a node through the search, wire it, change a constant
// and see the preview change, undo, refuse an invalid connection, save and check the file with
// `penumbra graph check`, compare a preview with `penumbra graph preview --node`, copy and
// paste, the colour picker, the main preview's orbit, zoom, meshes, glTF model and light, the
// warning before leaving with unsaved changes, and no console errors.
//
// Screenshots go to a temporary folder (printed); PENUMBRA_UPDATE_SCREENSHOTS=1 writes them
// to docs/editor.png and docs/editor-detail.png instead, so a test run leaves the tree clean.

import assert from "node:assert/strict";
import { cpSync, mkdtempSync, readFileSync, writeFileSync, mkdirSync } from "node:fs";
import { tmpdir } from "node:os";
import path from "node:path";
import { celProject, cli, launchBrowser, penumbraBinary, repo, startEditor, waitForPreviews } from "./harness.mjs";

const bin = penumbraBinary();
const dir = celProject();
// A glTF model in the project, for the main preview.
cpSync(path.join(repo, "assets/models"), path.join(dir, "cel/models"), { recursive: true });
const graphFile = path.join(dir, "cel/cel.graph.json");
const shots = process.env.PENUMBRA_UPDATE_SCREENSHOTS
  ? path.join(repo, "docs")
  : mkdtempSync(path.join(tmpdir(), "penumbra-editor-shots-"));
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
  mkdirSync(shots, { recursive: true });
  await page.screenshot({ path: path.join(shots, "editor.png") });
  // A closer look: the diffuse and specular parts.
  await page.evaluate(() => window.penumbra.useEditor.setState({ selection: ["n_dot_l", "diffuse_ramp", "half_sum", "specular_ramp"] }));
  await page.locator(".canvas").focus();
  await page.keyboard.press("f");
  await page.waitForTimeout(400);
  await page.evaluate(() => window.penumbra.useEditor.setState({ selection: [] }));
  await waitForPreviews(page);
  await page.screenshot({ path: path.join(shots, "editor-detail.png") });
  console.log(`  screenshots in ${shots}`);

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
    // Framing animates for 200 ms; on a loaded machine its last frame can come later, and a
    // drag that starts from a handle's place read mid-animation misses it. So wait until the
    // viewport has stopped moving.
    await page.evaluate(() => (window.__viewport = null));
    await page.waitForFunction(
      () => {
        const now = document.querySelector(".react-flow__viewport")?.style.transform;
        const still = now === window.__viewport;
        window.__viewport = now;
        return still;
      },
      null,
      { polling: 150 },
    );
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

  log("copy and paste: new ids, the same types, values and inner edges");
  await page.evaluate(() => window.penumbra.useEditor.setState({ selection: ["smoothness", "gloss"] }));
  await page.locator(".canvas").focus();
  await page.keyboard.press("Control+c");
  const nodesBeforePaste = await store(() => window.penumbra.useEditor.getState().doc.nodes.length);
  await page.keyboard.press("Control+v");
  await page.waitForFunction((n) => window.penumbra.useEditor.getState().doc.nodes.length === n + 2, nodesBeforePaste);
  const pasted = await store(() => {
    const s = window.penumbra.useEditor.getState();
    return { selection: s.selection, nodes: s.doc.nodes.filter((n) => s.selection.includes(n.id)), edges: s.doc.edges };
  });
  assert.equal(pasted.selection.length, 2);
  assert.ok(!pasted.selection.includes("gloss") && !pasted.selection.includes("smoothness"), pasted.selection.join());
  const pastedGloss = pasted.nodes.find((n) => n.type === "Multiply");
  const pastedSmooth = pasted.nodes.find((n) => n.type === "Property");
  const original = await store(() => window.penumbra.useEditor.getState().doc.nodes.find((n) => n.id === "gloss"));
  assert.deepEqual(pastedGloss.inputs, original.inputs);
  assert.equal(pastedSmooth.property, "_Gloss");
  assert.ok(pasted.edges.some((e) => e.from === `${pastedSmooth.id}.Out` && e.to === `${pastedGloss.id}.A`), "the edge between them");
  await page.waitForSelector(`.react-flow__node[data-id="${pastedGloss.id}"]`);
  // A second paste is another copy; undo removes it alone.
  await page.keyboard.press("Control+v");
  await page.waitForFunction((n) => window.penumbra.useEditor.getState().doc.nodes.length === n + 4, nodesBeforePaste);
  await page.keyboard.press("Control+z");
  await page.waitForFunction((n) => window.penumbra.useEditor.getState().doc.nodes.length === n + 2, nodesBeforePaste);
  await page.keyboard.press("Control+z");
  await page.waitForFunction((n) => window.penumbra.useEditor.getState().doc.nodes.length === n, nodesBeforePaste);

  log("the colour picker shows sRGB and stores linear values");
  const tint = page.locator('.bb-item[data-reference="_Tint"]');
  await tint.locator("button.tiny").first().click();
  const swatch = tint.locator('input[type="color"]');
  assert.equal(await swatch.inputValue(), "#ffffff");
  await swatch.fill("#808080");
  await page.waitForFunction(() => {
    const p = window.penumbra.useEditor.getState().doc.properties.find((p) => p.reference === "_Tint");
    return Array.isArray(p.default) && p.default[0] < 0.5;
  });
  const tintValue = await store(() => window.penumbra.useEditor.getState().doc.properties.find((p) => p.reference === "_Tint").default);
  // sRGB 128/255 is linear ((128/255 + 0.055) / 1.055)^2.4 = 0.21586; alpha kept.
  for (const c of tintValue.slice(0, 3)) assert.ok(Math.abs(c - 0.21586) < 1e-4, String(tintValue));
  assert.equal(tintValue[3], 1);
  // A linear 0.5 in the file shows as sRGB 188 (#bcbcbc).
  await page.evaluate(() => {
    const s = window.penumbra.useEditor.getState();
    const doc = structuredClone(s.doc);
    doc.properties.find((p) => p.reference === "_Tint").default = [0.5, 0.5, 0.5, 1];
    window.penumbra.useEditor.setState({ doc });
  });
  await page.waitForFunction(() => document.querySelector('.bb-item[data-reference="_Tint"] input[type="color"]').value === "#bcbcbc");
  await page.locator(".canvas").focus();
  await page.keyboard.press("Control+z");
  await page.keyboard.press("Control+z");
  await page.waitForFunction(() => document.querySelector('.bb-item[data-reference="_Tint"] input[type="color"]').value === "#ffffff");
  await tint.locator("button.tiny").first().click();

  log("main preview: the keyword toggle changes the image");
  const mainKey = async () => (await page.locator("img.main-img").getAttribute("src"));
  const mainBytes = () =>
    page.evaluate(async () => {
      const img = document.querySelector("img.main-img");
      const r = await fetch(img.src);
      return [...new Uint8Array(await r.arrayBuffer())];
    });
  const mainChanged = (k) => page.waitForFunction((k) => {
    const img = document.querySelector("img.main-img");
    return img && img.getAttribute("src") !== k && img.complete && img.naturalWidth > 0;
  }, k);
  // Let the previews of the last edit arrive first.
  await page.waitForTimeout(1500);
  await waitForPreviews(page);
  const mainBefore = await mainKey();
  await page.locator(".main-preview label", { hasText: "Use Fresnel" }).locator("input").uncheck();
  await page.waitForFunction((k) => document.querySelector("img.main-img")?.getAttribute("src") !== k, mainBefore);
  await page.locator(".main-preview label", { hasText: "Use Fresnel" }).locator("input").check();
  await page.waitForFunction((k) => document.querySelector("img.main-img")?.getAttribute("src") === k, mainBefore);

  log("main preview: drag orbits, the wheel zooms, double-click resets");
  await page.waitForFunction(() => document.querySelector("img.main-img")?.complete);
  const front = await mainBytes();
  const view = page.locator(".main-view");
  const vb = await view.boundingBox();
  const [cx, cy] = [Math.round(vb.x + vb.width / 2), Math.round(vb.y + vb.height / 2)];
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx + 60, cy + 40, { steps: 4 });
  await page.mouse.up();
  const orbited = await store(() => window.penumbra.useEditor.getState().mainView);
  assert.equal(orbited.yaw, -30, JSON.stringify(orbited));
  assert.equal(orbited.pitch, 20, JSON.stringify(orbited));
  await mainChanged(mainBefore);
  // The latest view's image, once the requests in flight have settled.
  await page.waitForTimeout(500);
  await page.waitForFunction(() => document.querySelector("img.main-img")?.complete);
  const orbitKey = await mainKey();
  const orbitBytes = await mainBytes();
  assert.notDeepEqual(orbitBytes, front, "the orbited image differs");
  // Byte-identical to `penumbra graph preview --main` with the same orbit (the file saved).
  await page.keyboard.press("Control+s");
  await page.waitForFunction(() => !document.querySelector(".dirty"));
  const orbitFile = path.join(dir, "main-orbit.png");
  cli(bin, ["graph", "preview", graphFile, "--main", "--yaw", "-30", "--pitch", "20", "--size", "256", "--out", orbitFile]);
  assert.deepEqual(orbitBytes, [...readFileSync(orbitFile)], "the CLI's orbited main preview");
  await page.mouse.move(cx, cy);
  await page.mouse.wheel(0, -400);
  await page.waitForFunction(() => window.penumbra.useEditor.getState().mainView.zoom > 1.5);
  await mainChanged(orbitKey);
  await view.dblclick();
  await page.waitForFunction(() => {
    const v = window.penumbra.useEditor.getState().mainView;
    return v.yaw === 0 && v.pitch === 0 && v.zoom === 1;
  });
  await page.waitForFunction((k) => document.querySelector("img.main-img")?.getAttribute("src") === k, mainBefore);
  assert.deepEqual(await mainBytes(), front, "the default view again, from the cache");

  log("main preview: the light moves; meshes and a glTF model of the project");
  await page.locator(".light-azimuth").fill("150");
  await mainChanged(mainBefore);
  const lightKey = await mainKey();
  await page.getByRole("button", { name: "default light" }).click();
  await page.waitForFunction((k) => document.querySelector("img.main-img")?.getAttribute("src") === k, mainBefore);
  assert.notEqual(lightKey, mainBefore);
  await page.locator("select.main-mesh").selectOption("cube");
  await mainChanged(mainBefore);
  const cubeKey = await mainKey();
  await page.locator("select.main-mesh").selectOption("model:models/demo_model.gltf");
  await mainChanged(cubeKey);
  const model = await page.evaluate(async () => {
    const img = document.querySelector("img.main-img");
    const c = document.createElement("canvas");
    c.width = img.naturalWidth;
    c.height = img.naturalHeight;
    const g = c.getContext("2d");
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let covered = 0;
    for (let i = 3; i < d.length; i += 4) if (d[i] > 0) covered++;
    return covered / (c.width * c.height);
  });
  // The demo model (a rounded box) covers part of the view, not all of it.
  assert.ok(model > 0.1 && model < 0.6, `model coverage ${model}`);
  const modelFile = path.join(dir, "main-model.png");
  cli(bin, ["graph", "preview", graphFile, "--main", "--model", path.join(dir, "cel/models/demo_model.gltf"), "--size", "256", "--out", modelFile]);
  assert.deepEqual(await mainBytes(), [...readFileSync(modelFile)], "the CLI's main preview of the model");
  await page.locator("select.main-mesh").selectOption("sphere");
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

  log("leaving with unsaved changes asks first");
  await frame(["float"]);
  const leaveField = page.locator('.react-flow__node[data-id="float"] [data-port="X"] input');
  await leaveField.fill("0.25");
  await leaveField.press("Enter");
  await page.waitForSelector(".dirty");
  // Reloading asks (page.close with runBeforeUnload shows no dialog in this chromium; a
  // navigation does). Dismissing keeps the page and its unsaved document.
  const dialog = page.waitForEvent("dialog", { timeout: 20000 });
  page.reload().catch(() => {});
  const asked = await dialog;
  assert.equal(asked.type(), "beforeunload");
  await asked.dismiss();
  await page.waitForTimeout(300);
  assert.equal(
    await store(() => window.penumbra.useEditor.getState().doc.nodes.find((n) => n.id === "float").inputs.X),
    0.25,
    "the unsaved edit is still there",
  );
  await page.waitForSelector(".dirty");
  // Saved: it reloads without asking.
  await page.keyboard.press("Control+s");
  await page.waitForFunction(() => !document.querySelector(".dirty"));
  let askedAgain = false;
  page.once("dialog", (d) => {
    askedAgain = true;
    void d.accept();
  });

  log("no console errors");
  // The one refused save above is answered 409, which chromium logs as a failed resource.
  const expected = (m) => /status of 409 \(Conflict\)/.test(m);
  assert.equal(consoleErrors.filter(expected).length, 1, "the refused save");
  assert.deepEqual(consoleErrors.filter((m) => !expected(m)), []);
  await page.reload();
  await page.waitForSelector(".react-flow__node-graph");
  assert.equal(askedAgain, false, "a saved graph reloads without asking");

  log("a full-screen graph: the kind keeps only its settings and blocks; its main preview draws");
  await waitForPreviews(page);
  // The reload reopened the sub graph opened last: back to the cel graph.
  const graphSelect = page.locator("select").first();
  const celOption = await graphSelect.locator("option", { hasText: "cel.graph.json" }).first().getAttribute("value");
  await graphSelect.selectOption(celOption);
  await page.waitForSelector('.react-flow__node[data-id="float"]');
  await page.waitForSelector("img.main-img", { timeout: 60000 });
  await page.evaluate(() => window.penumbra.useEditor.setState({ selection: [] }));
  const previewBefore = await page.locator("img.main-img").getAttribute("src");
  await page
    .locator("label.row")
    .filter({ has: page.locator("span.row-label", { hasText: /^kind$/ }) })
    .locator("select")
    .selectOption("fullscreen", { force: true });
  await page.waitForSelector('label.row:has-text("blend mode")');
  const fullScreen = await store(() => window.penumbra.useEditor.getState().doc);
  assert.equal(fullScreen.kind, "fullscreen");
  for (const key of Object.keys(fullScreen.outputs)) assert.ok(["BaseColor", "Alpha"].includes(key), `block ${key} dropped`);
  for (const key of Object.keys(fullScreen.settings ?? {})) assert.ok(["blend", "depth_test", "depth_write"].includes(key), `setting ${key} dropped`);
  // It compiles (the cel graph's Use Fresnel keyword, no longer reached, is only a warning).
  await page.waitForFunction(() => {
    const check = window.penumbra.useEditor.getState().check;
    return check && check.errors.length === 0 && JSON.stringify(check.warnings).includes("FRESNEL_ON");
  });
  await page.waitForFunction((k) => {
    const img = document.querySelector("img.main-img");
    return img && img.getAttribute("src") !== k && img.complete && img.naturalWidth > 0;
  }, previewBefore);
  assert.deepEqual(consoleErrors.filter((m) => !expected(m)), [], "no console errors");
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

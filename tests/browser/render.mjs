// Renders lumitex's outputs in headless Chromium, as most glTF and VRML users see
// them: three.js (GLTFLoader + DRACOLoader) for the .glb, X_ITE (<x3d-canvas>)
// for the .wrl, each from the scene's camera and from a far camera (the same
// view, FAR metres further back, where the viewers sample the atlases' mip chain).
//
//   node tests/browser/render.mjs OUTDIR STEM SHOTDIR [--far METRES] [--only NAME,...]
//
// Files are served on 127.0.0.1 only: OUTDIR as /out/, the npm packages of
// .npm-tools/ as /npm/. Writes SHOTDIR/{three,x_ite}_{near,far}.png,
// SHOTDIR/three_near_facing.png (how squarely each pixel's surface faces the
// camera) and
// SHOTDIR/console.json (every console error and page error, per page), and exits
// 1 if a page did not finish or logged an error.
import { createServer } from "node:http";
import { readFile, writeFile, mkdir } from "node:fs/promises";
import { existsSync } from "node:fs";
import { extname, join, normalize, resolve, dirname } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const repo = resolve(here, "..", "..");
const npm = join(repo, ".npm-tools", "node_modules");
const { default: puppeteer } = await import(join(npm, "puppeteer-core", "lib", "esm", "puppeteer", "puppeteer-core.js"));

const args = process.argv.slice(2);
if (args.length < 3) {
  console.error("usage: node tests/browser/render.mjs OUTDIR STEM SHOTDIR [--far METRES]");
  process.exit(2);
}
const [outDir, stem, shotDir] = args;
const far = args.includes("--far") ? Number(args[args.indexOf("--far") + 1]) : 12;
const W = 640, H = 480;

// X_ITE lays its canvas out from its stylesheet: served as anything but
// text/css, the browser ignores it and the canvas reads back at the wrong size.
const types = { ".html": "text/html", ".js": "text/javascript", ".mjs": "text/javascript", ".css": "text/css",
                ".wasm": "application/wasm", ".json": "application/json", ".png": "image/png", ".jpg": "image/jpeg",
                ".glb": "model/gltf-binary", ".gltf": "model/gltf+json", ".bin": "application/octet-stream",
                ".wrl": "model/vrml", ".wrz": "model/vrml", ".x3d": "model/x3d+xml" };
const pages = new Map();

function under(root, rel) {
  const p = normalize(join(root, decodeURIComponent(rel)));
  return p.startsWith(root) ? p : null;
}

const server = createServer(async (req, res) => {
  const url = new URL(req.url, "http://127.0.0.1");
  let file = null;
  if (url.pathname === "/favicon.ico") { res.writeHead(204); res.end(); return; }
  if (pages.has(url.pathname)) {
    // As a real server would: served as text/html, X_ITE takes the wrapper
    // scene for a web page and navigates the window to it.
    res.writeHead(200, { "Content-Type": types[extname(url.pathname)] || "text/html" });
    res.end(pages.get(url.pathname));
    return;
  }
  if (url.pathname.startsWith("/out/")) file = under(resolve(outDir), url.pathname.slice(5));
  else if (url.pathname.startsWith("/npm/")) file = under(npm, url.pathname.slice(5));
  if (!file || !existsSync(file)) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { "Content-Type": types[extname(file)] || "application/octet-stream" });
  res.end(await readFile(file));
});
await new Promise((ok) => server.listen(0, "127.0.0.1", ok));
const base = `http://127.0.0.1:${server.address().port}`;

// three.js: STEM.glb, or STEM.gltf (--gltf-separate) without one; the glTF's
// first camera, moved `back` metres along its view. With
// `facing`, every surface shows |cos| of the angle between its (flat) normal
// and the view ray as grey, 255 facing the camera, 0 edge-on: where a viewer's
// mip level goes to the coarsest at grazing angles (check_browser.py).
const FACING = `new THREE.ShaderMaterial({ side: THREE.DoubleSide,
  vertexShader: "varying vec3 p; void main() { vec4 v = modelViewMatrix * vec4(position, 1.0); p = v.xyz; gl_Position = projectionMatrix * v; }",
  fragmentShader: "varying vec3 p; void main() { vec3 n = normalize(cross(dFdx(p), dFdy(p))); float f = abs(dot(n, normalize(-p))); gl_FragColor = vec4(vec3(f), 1.0); }" })`;
const threePage = (back, facing = false) => `<!doctype html><html><head><style>body{margin:0}canvas{display:block}</style>
<script type="importmap">{"imports":{"three":"/npm/three/build/three.module.js","three/addons/":"/npm/three/examples/jsm/"}}</script>
</head><body><script type="module">
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";
import { DRACOLoader } from "three/addons/loaders/DRACOLoader.js";
const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(${W}, ${H});
renderer.outputColorSpace = THREE.SRGBColorSpace;
renderer.toneMapping = THREE.NoToneMapping;
document.body.appendChild(renderer.domElement);
const draco = new DRACOLoader();
draco.setDecoderPath("/npm/three/examples/jsm/libs/draco/");
const loader = new GLTFLoader();
loader.setDRACOLoader(draco);
loader.load("/out/${encodeURIComponent(stem)}.${existsSync(join(outDir, stem + ".glb")) ? "glb" : "gltf"}", (gltf) => {
  const scene = gltf.scene;
  scene.updateMatrixWorld(true);
  if (${facing}) { const m = ${FACING}; scene.traverse((o) => { if (o.isMesh) o.material = m; }); }

  let camera = gltf.cameras[0];
  if (!camera) throw new Error("the glb has no camera");
  camera.aspect = ${W} / ${H};
  camera.updateProjectionMatrix();
  const forward = new THREE.Vector3();
  camera.getWorldDirection(forward);
  const pos = new THREE.Vector3();
  camera.getWorldPosition(pos);
  const quat = new THREE.Quaternion();
  camera.getWorldQuaternion(quat);
  const cam = camera.clone();
  cam.position.copy(pos.addScaledVector(forward, -${back}));
  cam.quaternion.copy(quat);
  cam.far = Math.max(cam.far, 1000);
  cam.updateProjectionMatrix();
  cam.updateMatrixWorld(true);
  renderer.render(scene, cam);
  window.lumitexDone = true;
}, undefined, (e) => { console.error("GLTFLoader: " + e); });
</script></body></html>`;

// X_ITE: a wrapper scene whose first Viewpoint (the one bound) is the scene's
// own, `back` metres further back, and which inlines the scene.
async function xitePage(back) {
  const wrl = await readFile(join(outDir, stem + ".wrl"), "utf8");
  const m = /Viewpoint\s*\{([^}]*)\}/.exec(wrl);
  if (!m) throw new Error(stem + ".wrl has no Viewpoint");
  const num = (name, n, dflt) => {
    const r = new RegExp(name + "\\s+([-0-9.eE+\\s]+)").exec(m[1]);
    if (!r) return dflt;
    return r[1].trim().split(/\s+/).slice(0, n).map(Number);
  };
  const p = num("position", 3, [0, 0, 10]);
  const o = num("orientation", 4, [0, 0, 1, 0]);
  const fov = num("fieldOfView", 1, [0.785398])[0];
  // The view direction: (0, 0, -1) rotated by the orientation (axis, angle).
  const [ax, ay, az, a] = o, len = Math.hypot(ax, ay, az) || 1;
  const k = [ax / len, ay / len, az / len], v = [0, 0, -1], c = Math.cos(a), s = Math.sin(a);
  const kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
  const cross = [k[1] * v[2] - k[2] * v[1], k[2] * v[0] - k[0] * v[2], k[0] * v[1] - k[1] * v[0]];
  const f = v.map((vi, i) => vi * c + cross[i] * s + k[i] * kv * (1 - c));
  const q = p.map((pi, i) => pi - back * f[i]);
  const scene = `#VRML V2.0 utf8
NavigationInfo { headlight FALSE type "NONE" }
Viewpoint { position ${q.join(" ")} orientation ${o.join(" ")} fieldOfView ${fov} }
Inline { url "/out/${encodeURIComponent(stem)}.wrl" }
`;
  const name = `/out-view-${back}.wrl`;
  pages.set(name, scene);
  return `<!doctype html><html><head><style>body{margin:0}</style>
<link rel="stylesheet" href="/npm/x_ite/dist/x_ite.css"></head><body>
<x3d-canvas id="c" preserveDrawingBuffer="true" antialiased="false" contentScale="1"
  splashScreen="false" notifications="false" timings="false" contextMenu="false"
  style="width:${W}px;height:${H}px;display:block"></x3d-canvas>
<script src="/npm/x_ite/dist/x_ite.min.js"></script>
<script>
X3D(async () => {
  const browser = X3D.getBrowser("#c");
  try {
    await browser.loadURL(new X3D.MFString("${name}"));
  } catch (e) { console.error("X_ITE loadURL: " + e); return; }

  // The Inline and its textures load after loadURL resolves: give them time.
  setTimeout(() => { window.lumitexDone = true; }, 3000);
}).catch((e) => console.error("X_ITE: " + e));
</script></body></html>`;
}

const chromium = process.env.LUMITEX_CHROMIUM || "/usr/bin/chromium";
const browser = await puppeteer.launch({
  executablePath: chromium, headless: true,
  args: ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
         "--disable-background-networking", "--no-first-run", `--window-size=${W},${H}`],
});
await mkdir(shotDir, { recursive: true });
const log = {};
let failed = false;
const jobs = [["three_near", threePage(0)], ["three_far", threePage(far)], ["three_near_facing", threePage(0, true)]];
if (existsSync(join(outDir, stem + ".wrl"))) jobs.push(["x_ite_near", await xitePage(0)], ["x_ite_far", await xitePage(far)]);
const only = args.includes("--only") ? args[args.indexOf("--only") + 1].split(",") : null;
if (only) jobs.splice(0, jobs.length, ...jobs.filter(([name]) => only.includes(name)));
for (const [name, html] of jobs) {
  pages.set(`/${name}.html`, html);
  const page = await browser.newPage();
  await page.setViewport({ width: W, height: H, deviceScaleFactor: 1 });
  const errors = [];
  page.on("console", (m) => { if (process.env.LUMITEX_BROWSER_VERBOSE) console.log(`  [${name} ${m.type()}] ${m.text()}`); if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("requestfailed", (r) => errors.push("request failed: " + r.url()));
  page.on("response", (r) => { if (r.status() >= 400) errors.push(`HTTP ${r.status()}: ${r.url()}`); });
  await page.bringToFront();
  await page.goto(`${base}/${name}.html`);
  try {
    await page.waitForFunction("window.lumitexDone === true", { polling: 250, timeout: Number(process.env.LUMITEX_BROWSER_TIMEOUT_MS || 120000) });
  } catch (e) {
    const at = await Promise.race([page.evaluate("location.href"),
                                   new Promise((ok) => setTimeout(() => ok("page not answering"), 5000))]);
    errors.push("did not finish: " + e.message + " (page at " + at + ")");
  }
  await page.screenshot({ path: join(shotDir, name + ".png"), clip: { x: 0, y: 0, width: W, height: H } });
  log[name] = errors;
  if (errors.length) failed = true;
  console.log(`${name}: ${errors.length ? errors.length + " error(s): " + errors.join(" | ") : "rendered"}`);
  await page.close();
}
await browser.close();
server.close();
await writeFile(join(shotDir, "console.json"), JSON.stringify(log, null, 1));
process.exit(failed ? 1 : 0);

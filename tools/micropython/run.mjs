// Run a Python script under real MicroPython (the WebAssembly port) in Node.js.
//
//   node tools/micropython/run.mjs [--put HOST_FILE=MP_PATH]... SCRIPT.py
//
// Each --put copies a host file into MicroPython's in-memory filesystem (directories are
// created); "/lib" is on MicroPython's sys.path, so --put src/pendolo/controllers/pid.py=
// /lib/pendolo/controllers/pid.py makes `import pendolo.controllers.pid` work. The script's
// output goes to stdout; an uncaught Python exception prints its traceback on stderr and
// exits with status 1. pendolo's tests use this to run the board-side controllers under
// the interpreter the board runs (tests/controllers/micropython.py).
import fs from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const entry = path.join(here, "node_modules", "@micropython",
                        "micropython-webassembly-pyscript", "micropython.mjs");

function usage(message) {
  process.stderr.write(`run.mjs: ${message}\n`);
  process.stderr.write("usage: node run.mjs [--put HOST_FILE=MP_PATH]... SCRIPT.py\n");
  process.exit(2);
}

const puts = [];
let script = null;
const args = process.argv.slice(2);
for (let i = 0; i < args.length; i++) {
  if (args[i] === "--put") {
    const spec = args[++i];
    const eq = spec === undefined ? -1 : spec.indexOf("=");
    if (eq < 1) usage(`--put needs HOST_FILE=MP_PATH, got ${spec}`);
    puts.push([spec.slice(0, eq), spec.slice(eq + 1)]);
  } else if (script === null) {
    script = args[i];
  } else {
    usage(`one script only, got ${script} and ${args[i]}`);
  }
}
if (script === null) usage("no script given");
if (!fs.existsSync(entry)) {
  usage(`MicroPython is not installed: run npm ci --prefix ${here}`);
}

const { loadMicroPython } = await import(entry);
const out = [];
const err = [];
const mp = await loadMicroPython({
  heapsize: 8 * 1024 * 1024,
  stdout: (line) => out.push(line),
  stderr: (line) => err.push(line),
});

function mkdirs(dir) {
  let current = "";
  for (const part of dir.split("/").filter(Boolean)) {
    current += "/" + part;
    try { mp.FS.mkdir(current); } catch (e) { /* exists */ }
  }
}

for (const [host, target] of puts) {
  mkdirs(path.posix.dirname(target));
  mp.FS.writeFile(target, fs.readFileSync(host));
}

let status = 0;
try {
  mp.runPython(fs.readFileSync(script, "utf8"));
} catch (e) {
  err.push(String(e.message === undefined ? e : e.message));
  status = 1;
}
// Set the status and let Node exit by itself: process.exit() could cut a piped stdout short.
process.exitCode = status;
if (out.length) process.stdout.write(out.join("\n") + "\n");
if (err.length) process.stderr.write(err.join("\n") + "\n");

// Builds viewer.bundle.js from src/viewer.js (three.js and esbuild as pinned by
// package-lock.json) and writes manifest.json with the bundle's sha256, which the tests
// check against the committed bundle. Run through `make viewer` (npm ci, then this).
import { createHash } from "node:crypto";
import { readFileSync, writeFileSync } from "node:fs";
import { buildSync, version as esbuildVersion } from "esbuild";

const OUT = "viewer.bundle.js";
const options = {
  entryPoints: ["src/viewer.js"], bundle: true, minify: true, format: "iife",
  target: "es2020", charset: "utf8", legalComments: "eof", outfile: OUT, logLevel: "warning",
};
buildSync(options);
const bytes = readFileSync(OUT);
const lock = JSON.parse(readFileSync("package-lock.json", "utf8"));
const manifest = {
  bundle: OUT,
  sha256: createHash("sha256").update(bytes).digest("hex"),
  bytes: bytes.length,
  three: lock.packages["node_modules/three"].version,
  esbuild: esbuildVersion,
  rebuild: "make viewer",
};
writeFileSync("manifest.json", JSON.stringify(manifest, null, 2) + "\n");
console.log(`${OUT}: ${bytes.length} bytes, sha256 ${manifest.sha256}`);

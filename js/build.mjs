// Bundles the view (src/widget.ts, three.js and three-mesh-bvh included) into one ES
// module that anywidget loads from tabby_widget/static/widget.js. No CDN at run time.
//   node build.mjs          production bundle (minified)
//   node build.mjs --watch  rebuild on change; with ANYWIDGET_HMR=1 in the kernel's
//                           environment anywidget reloads open views on every rebuild.
import { mkdir } from "node:fs/promises";
import { dirname, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import * as esbuild from "esbuild";

const here = dirname(fileURLToPath(import.meta.url));
const outfile = resolve(here, "../tabby_widget/static/widget.js");
const watch = process.argv.includes("--watch");

/** @type {import("esbuild").BuildOptions} */
const options = {
  entryPoints: [resolve(here, "src/widget.ts")],
  outfile,
  bundle: true,
  format: "esm",
  platform: "browser",
  target: ["es2022"],
  minify: !watch,
  sourcemap: watch ? "inline" : false,
  legalComments: "eof",
  logLevel: "info",
  define: { "process.env.NODE_ENV": watch ? '"development"' : '"production"' },
};

await mkdir(dirname(outfile), { recursive: true });
if (watch) {
  const ctx = await esbuild.context(options);
  await ctx.watch();
} else {
  await esbuild.build(options);
}

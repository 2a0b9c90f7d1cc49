import { defineConfig } from "vite";
import react from "@vitejs/plugin-react";

// The page is served by `penumbra edit` from dist/; the API is on the same origin.
export default defineConfig({
  plugins: [react()],
  base: "/",
  build: { outDir: "dist", emptyOutDir: true, chunkSizeWarningLimit: 2000 },
});

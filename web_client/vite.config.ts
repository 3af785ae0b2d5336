import { fileURLToPath } from 'node:url';
import { defineConfig } from 'vitest/config';

// The stipple shaders are the shared files in proto/shaders (the same ones the C++ previewer
// compiles), imported with `?raw` through this alias; never copied into web_client.
const shaders = fileURLToPath(new URL('../proto/shaders', import.meta.url));

export default defineConfig({
  base: './',
  resolve: { alias: { '@shaders': shaders } },
  server: { fs: { allow: ['..'] } },
  worker: { format: 'es' },
  build: { outDir: 'dist', emptyOutDir: true, chunkSizeWarningLimit: 1500, target: 'es2022' },
  test: {
    include: ['test/**/*.test.ts'],
    environment: 'node',
    testTimeout: 60000,
  },
});

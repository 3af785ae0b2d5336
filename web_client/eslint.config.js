// ESLint for the web client (ctest eslint, label lint): `npm run lint`. A small set that finds
// defects: ESLint's and typescript-eslint's recommended rules, plus the type-aware rules for
// promises (a dropped or misused promise loses an error silently), exhaustive switches over unions
// and `===` (except `== null`). Layout is left to the editor; tsc (strict, noUnused*) already
// checks types and unused names.
import js from '@eslint/js';
import globals from 'globals';
import tseslint from 'typescript-eslint';

export default tseslint.config(
  { ignores: ['dist/', 'node_modules/'] },
  js.configs.recommended,
  ...tseslint.configs.recommended,
  {
    files: ['**/*.ts'],
    languageOptions: {
      parserOptions: { projectService: true, tsconfigRootDir: import.meta.dirname },
      globals: { ...globals.browser, ...globals.worker },
    },
    rules: {
      '@typescript-eslint/no-floating-promises': 'error',
      '@typescript-eslint/no-misused-promises': 'error',
      '@typescript-eslint/await-thenable': 'error',
      '@typescript-eslint/no-unnecessary-type-assertion': 'error',
      // A switch over a union must handle every member, or say `default:` for the rest.
      '@typescript-eslint/switch-exhaustiveness-check': ['error', { considerDefaultExhaustiveForUnions: true }],
      eqeqeq: ['error', 'smart'],
    },
  },
);

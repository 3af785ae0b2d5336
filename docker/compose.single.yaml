# One machine: the server supervises its workers; all state in the `data` volume (SQLite + files).
services:
  stippler:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "8080:8080"
    volumes:
      - data:/data
    environment:
      - STIPPLE_TOKEN=${STIPPLE_TOKEN:-}
volumes:
  data:

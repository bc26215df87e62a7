# The image of deploy/compose.yaml: muster and its dependencies (the eclipse-zenoh wheel brings
# Zenoh; no zenohd needed, `muster router` is the router).
FROM python:3.11-slim
WORKDIR /usr/local/lib/muster
COPY . .
RUN pip install --no-cache-dir -e . && useradd --system muster
USER muster

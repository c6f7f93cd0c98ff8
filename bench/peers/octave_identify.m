% Peer comparison: Octave's control package (SLICOT IB01AD/IB01BD) on flapkit's sample record.
% Run from the repository root: octave --no-gui -q bench/peers/octave_identify.m
% (apt-get install octave octave-control; not a test dependency). It prints, per method and
% order, the wall time and the worst relative frequency-response error against
% data/truth_plant.json from 10 Hz to 2 kHz, the same measure as bench/identify_study.cc.
pkg load control
raw = dlmread('data/ident.csv', ',', 5, 0);   % 4 comment lines + the header
u = raw(:, 2); y = raw(:, 3);
u = u - mean(u); y = y - mean(y);
fs = 10000;
txt = fileread('data/truth_plant.json');
% Minimal reader for the truth plant (flapkit.statespace/1, row-major nested arrays).
function M = mat(txt, key)
  i = strfind(txt, ['"' key '":']);
  s = txt(i + numel(key) + 3:end);
  depth = 0; j = 1;
  while true
    c = s(j);
    if c == '[', depth = depth + 1; elseif c == ']', depth = depth - 1; if depth == 0, break; end, end
    j = j + 1;
  end
  body = s(1:j);
  rows = regexp(body(2:end-1), '\[([^\[\]]*)\]', 'tokens');
  M = zeros(numel(rows), numel(str2num(rows{1}{1})));
  for r = 1:numel(rows), M(r, :) = str2num(rows{r}{1}); end
end
truth = ss(mat(txt, 'A'), mat(txt, 'B'), mat(txt, 'C'), mat(txt, 'D'), 1 / fs);
f = logspace(1, log10(2000), 1000);
Ht = squeeze(freqresp(truth, 2 * pi * f));
dat = iddata(y, u, 1 / fs);
for order = [20 48]
  try
    tic; sys = n4sid(dat, order); t = toc;
    H = squeeze(freqresp(sys(1, 1), 2 * pi * f));
    printf('octave n4sid order %d: %.2f s, worst error %.3f %%\n', order, t, 100 * max(abs(H - Ht) ./ abs(Ht)));
  catch err
    printf('octave n4sid order %d: failed: %s\n', order, err.message);
  end
end
try
  tic; sys = arx(dat, 'na', 48, 'nb', 48); t = toc;
  printf('octave arx 48/48: %.2f s\n', t);
catch err
  printf('octave arx 48/48: failed: %s\n', err.message);
end
